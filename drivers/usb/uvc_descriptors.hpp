#pragma once
// What a UVC camera says it can stream, read from its configuration descriptor (UVC 1.5,
// sections 3.7 "VideoControl Interface Descriptors" and 3.9 "VideoStreaming Interface
// Descriptors"; the uncompressed and frame-based payload specifications for the format and
// frame layouts). The bytes come from the device and are not trusted: every descriptor's length
// is checked against the bytes left and against the fields its type needs before a field is read,
// and anything the parser cannot accept ends the parse with a status naming the problem and the
// byte offset of the descriptor it is in. Called when a camera is found, not per frame.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace respgate::uvc {

enum class UvcDescriptorStatus : std::uint8_t {
  kOk,
  kEmpty,                    // no bytes at all
  kNotAConfiguration,        // the first descriptor is not a configuration descriptor (type 2)
  kTruncatedDescriptor,      // one byte left where a descriptor begins: no room for bLength and bDescriptorType
  kLengthTooSmall,           // bLength 0 or 1 (it counts itself and bDescriptorType; 0 would never advance)
  kLengthBeyondEnd,          // bLength runs past the end of the configuration
  kTotalLengthBeyondData,    // the configuration's wTotalLength is more than the bytes received
  kDescriptorTooShort,       // bLength shorter than the fields its type and subtype call for
  kFrameBeforeFormat,        // a frame descriptor with no format descriptor before it in its interface
  kFrameDoesNotMatchFormat,  // an uncompressed frame under a frame-based format, or the other way round
  kZeroFrameInterval,        // a frame interval of 0 (an infinite frame rate)
  kTooManyFormats,           // more formats in one streaming interface than kMaxUvcFormats
  kTooManyFrames,            // more frames in one format than kMaxUvcFramesPerFormat
  kTooManyInterfaces,        // more video interfaces, alternate settings or endpoints than the limits below
};
inline constexpr std::size_t kUvcDescriptorStatusCount = 14;

// Limits on what one device may announce: far above any camera seen, low enough that a hostile
// descriptor cannot make the parser allocate without bound.
inline constexpr std::size_t kMaxUvcFormats = 32;
inline constexpr std::size_t kMaxUvcFramesPerFormat = 64;
inline constexpr std::size_t kMaxUvcInterfaces = 16;         // VideoControl plus VideoStreaming
inline constexpr std::size_t kMaxUvcAlternateSettings = 32;  // per streaming interface
inline constexpr std::size_t kMaxUvcEndpointsPerSetting = 4;

// The pixel formats a format descriptor's GUID names, as the Linux uvcvideo driver's table has
// them (drivers/media/usb/uvc and include/linux/usb/uvc.h); kUnknown keeps the raw GUID.
enum class UvcPixelCode : std::uint8_t {
  kUnknown,
  kZ16,         // 'Z16 ': 16-bit depth
  kY16,         // 'Y16 ': 16-bit grey (amplitude, infrared)
  kY8,          // 'Y8  '
  kGrey,        // 'GREY'
  kY800,        // 'Y800'
  kL8,          // D3DFMT_L8 (0x32): 8-bit grey, Windows naming
  kL8Infrared,  // KSMEDIA_L8_IR: 8-bit infrared, Windows naming
  kY8I,         // 'Y8I ': left and right 8-bit infrared, interleaved
  kY12I,        // 'Y12I': left and right 12-bit infrared, packed
  kInvz,        // 'INVZ': 16-bit depth (Intel SR300/F200)
  kInzi,        // 'INZI': infrared 10-bit and depth 16-bit (Intel SR300/F200)
  kInvi,        // 'INVI': 10-bit infrared (Intel SR300/F200)
  kYuy2,        // 'YUY2'
  kUyvy,        // 'UYVY'
};

using UvcGuid = std::array<std::uint8_t, 16>;  // as the descriptor carries it, byte 0 first

[[nodiscard]] UvcPixelCode identify_uvc_pixel_format(const UvcGuid& guid) noexcept;
[[nodiscard]] const char* to_string(UvcPixelCode code) noexcept;
// The GUID as lsusb and the kernel print it: the first three groups little endian.
[[nodiscard]] std::string format_uvc_guid(const UvcGuid& guid);
// The inverse of format_uvc_guid ("xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx", hex digits in either
// case); nullopt for any other text.
[[nodiscard]] std::optional<UvcGuid> parse_uvc_guid(std::string_view text);

enum class UvcFormatKind : std::uint8_t { kUncompressed, kFrameBased };

// One frame size of a format, and the frame intervals (100 ns units) it offers.
struct UvcFrame {
  std::uint8_t frame_index = 0;
  std::uint16_t width_px = 0;
  std::uint16_t height_px = 0;
  std::uint32_t default_interval_100ns = 0;
  // bFrameIntervalType > 0: the discrete intervals. 0: a continuous range, min/max/step below.
  std::vector<std::uint32_t> discrete_intervals_100ns;
  bool continuous = false;
  std::uint32_t min_interval_100ns = 0;
  std::uint32_t max_interval_100ns = 0;
  std::uint32_t interval_step_100ns = 0;

  // The discrete rates, fastest first as the intervals come; for a continuous range, the
  // fastest and slowest rate.
  [[nodiscard]] std::vector<double> rates_hz() const;
};

struct UvcFormat {
  UvcFormatKind kind = UvcFormatKind::kUncompressed;
  std::uint8_t format_index = 0;
  std::uint8_t declared_frame_count = 0;  // bNumFrameDescriptors as announced
  UvcGuid guid{};
  UvcPixelCode pixel_code = UvcPixelCode::kUnknown;
  std::uint8_t bits_per_pixel = 0;
  std::uint8_t default_frame_index = 0;
  std::vector<UvcFrame> frames;
};

enum class UvcTransferType : std::uint8_t { kControl, kIsochronous, kBulk, kInterrupt };
[[nodiscard]] const char* to_string(UvcTransferType type) noexcept;

struct UvcEndpoint {
  std::uint8_t address = 0;  // bit 7 set: IN
  UvcTransferType transfer = UvcTransferType::kBulk;
  std::uint16_t max_packet_bytes = 0;     // wMaxPacketSize bits 0-10
  std::uint8_t extra_transactions = 0;    // wMaxPacketSize bits 11-12: high-bandwidth (USB 2) extra packets
  std::uint8_t superspeed_max_burst = 0;  // from the SuperSpeed endpoint companion, 0 without one
  std::uint8_t superspeed_iso_mult = 0;   // companion bmAttributes bits 0-1 (isochronous only)

  // Bytes the endpoint can move per service interval (one microframe for high speed):
  // packet size x (1 + extra transactions) x (1 + burst) x (1 + SuperSpeed mult).
  [[nodiscard]] std::uint32_t bytes_per_service_interval() const;
};

struct UvcAlternateSetting {
  std::uint8_t alternate_setting = 0;
  std::vector<UvcEndpoint> endpoints;
};

struct UvcStreamingInterface {
  std::uint8_t interface_number = 0;
  bool has_input_header = false;
  std::uint8_t declared_format_count = 0;  // bNumFormats of the input header
  std::uint8_t header_endpoint_address = 0;
  std::uint8_t terminal_link = 0;
  std::vector<UvcFormat> formats;
  std::vector<UvcAlternateSetting> alternate_settings;
};

struct UvcControlInterface {
  std::uint8_t interface_number = 0;
  bool has_header = false;
  std::uint16_t uvc_version_bcd = 0;  // bcdUVC: 0x0150 is UVC 1.5
  std::uint32_t clock_frequency_hz = 0;
};

struct UvcDeviceDescriptors {
  UvcDescriptorStatus status = UvcDescriptorStatus::kEmpty;
  std::size_t error_offset_bytes = 0;  // where the descriptor in error begins; 0 when kOk
  std::vector<UvcControlInterface> control_interfaces;
  std::vector<UvcStreamingInterface> streaming_interfaces;

  [[nodiscard]] bool ok() const { return status == UvcDescriptorStatus::kOk; }
  [[nodiscard]] bool has_video() const { return !control_interfaces.empty() || !streaming_interfaces.empty(); }
};

// configuration: the whole configuration descriptor (its first 9 bytes, then everything its
// wTotalLength covers). Bytes past wTotalLength are ignored. On error, the interfaces read before
// the bad descriptor are kept, but nothing should be streamed from such a device.
[[nodiscard]] UvcDeviceDescriptors parse_uvc_descriptors(std::span<const std::uint8_t> configuration);

[[nodiscard]] const char* to_string(UvcDescriptorStatus status) noexcept;

}  // namespace respgate::uvc
