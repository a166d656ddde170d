#pragma once
// Stream negotiation of a UVC camera, without libusb: the video probe and commit control block
// (UVC 1.5, section 4.3.1.1 "Video Probe and Commit Controls"), the choice of the format, frame
// and frame interval for a request from the parsed descriptors, the probe/commit sequence over a
// control channel the caller supplies (libusb on a device, a fake in tests), and the choice of
// the streaming interface's alternate setting for the bandwidth the device asked for. Every
// refusal is a status with a message that names what the device offered or answered. Called at
// open, not per frame.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "drivers/usb/uvc_descriptors.hpp"
#include "drivers/usb/uvc_frame_format.hpp"
#include "drivers/usb/uvc_transport.hpp"

namespace respgate::uvc {

// The control block's length follows the camera's bcdUVC: 1.0 has the fields up to
// dwMaxPayloadTransferSize, 1.1 adds the clock and version fields, 1.5 the encoder fields. A
// device checks wLength against its version, so the host must send exactly this many bytes.
inline constexpr std::size_t kUvcProbeLength10Bytes = 26;
inline constexpr std::size_t kUvcProbeLength11Bytes = 34;
inline constexpr std::size_t kUvcProbeLength15Bytes = 48;
[[nodiscard]] std::size_t uvc_probe_commit_length_bytes(std::uint16_t uvc_version_bcd) noexcept;

// bmHint bit 0: keep dwFrameInterval as asked (the only hint sent; the other fields are for
// compressed streams and left to the device).
inline constexpr std::uint16_t kUvcHintFrameIntervalFixed = 0x0001;

// The fields, little endian on the wire at the byte offsets given.
struct UvcProbeCommitBlock {
  std::uint16_t hint_bits = 0;                   // 0  bmHint
  std::uint8_t format_index = 0;                 // 2  bFormatIndex
  std::uint8_t frame_index = 0;                  // 3  bFrameIndex
  std::uint32_t frame_interval_100ns = 0;        // 4  dwFrameInterval
  std::uint16_t key_frame_rate = 0;              // 8  wKeyFrameRate
  std::uint16_t p_frame_rate = 0;                // 10 wPFrameRate
  std::uint16_t compression_quality = 0;         // 12 wCompQuality
  std::uint16_t compression_window_size = 0;     // 14 wCompWindowSize
  std::uint16_t delay_ms = 0;                    // 16 wDelay
  std::uint32_t max_video_frame_bytes = 0;       // 18 dwMaxVideoFrameSize
  std::uint32_t max_payload_transfer_bytes = 0;  // 22 dwMaxPayloadTransferSize
  // UVC 1.1
  std::uint32_t clock_frequency_hz = 0;  // 26 dwClockFrequency
  std::uint8_t framing_info_bits = 0;    // 30 bmFramingInfo
  std::uint8_t preferred_version = 0;    // 31 bPreferedVersion (sic)
  std::uint8_t min_version = 0;          // 32 bMinVersion
  std::uint8_t max_version = 0;          // 33 bMaxVersion
  // UVC 1.5
  std::uint8_t usage = 0;                       // 34 bUsage
  std::uint8_t bit_depth_luma = 0;              // 35 bBitDepthLuma
  std::uint8_t settings_bits = 0;               // 36 bmSettings
  std::uint8_t max_reference_frames_plus1 = 0;  // 37 bMaxNumberOfRefFramesPlus1
  std::uint16_t rate_control_modes_bits = 0;    // 38 bmRateControlModes
  std::uint64_t layout_per_stream_bits = 0;     // 40 bmLayoutPerStream

  bool operator==(const UvcProbeCommitBlock&) const = default;
};

// Writes the fields that fit in out (26, 34 or 48 bytes; any other size: false, nothing written).
[[nodiscard]] bool encode_uvc_probe_commit(const UvcProbeCommitBlock& block, std::span<std::uint8_t> out) noexcept;
// Reads the fields the bytes hold: at least the 26 bytes of UVC 1.0 (fewer: false); the 1.1
// fields only with 34 bytes or more, the 1.5 fields only with 48 or more; the rest stay 0.
// Bytes beyond 48 are ignored.
[[nodiscard]] bool decode_uvc_probe_commit(std::span<const std::uint8_t> in, UvcProbeCommitBlock& block) noexcept;

// Which format descriptor carries a pixel layout. kDepthZ16 is a format whose GUID is Z16
// ('Z16 ', 2036315a-0000-0010-8000-00aa00389b71) with 16 bits per pixel, at width x height.
// The two layouts with an amplitude image have no GUID in UVC nor in uvcvideo's table: each
// camera names its own, so they are matched only by the GUID the caller gives, on a format of
// 32 bits per pixel at width x height.
struct UvcStreamSelection {
  UvcTransportStatus status = UvcTransportStatus::kOk;  // kOk or kNotSupported
  std::string message;
  std::uint8_t format_index = 0;
  std::uint8_t frame_index = 0;
  std::uint32_t frame_interval_100ns = 0;  // the supported interval nearest the one asked for
  UvcFrame frame;                          // its descriptor, for checking the device's answer
  [[nodiscard]] bool ok() const { return status == UvcTransportStatus::kOk; }
};

// The first format of the interface that carries the layout (see above) and has a frame of
// width x height, and the interval of that frame nearest interval_100ns: of a discrete list
// the nearest (a tie goes to the shorter interval, the faster rate); of a continuous range the
// request clamped to min..max and rounded to the nearest min + k x step. Refused with the sizes
// the matching formats offer, or with the formats the interface has when none matches.
[[nodiscard]] UvcStreamSelection select_uvc_stream(const UvcStreamingInterface& interface, const UvcFrameFormat& format,
                                                   std::uint32_t interval_100ns, const UvcGuid* format_guid = nullptr);

// The nearest interval of the frame to the one asked for (as select_uvc_stream chooses it), and
// whether an interval is one the frame offers.
[[nodiscard]] std::uint32_t nearest_uvc_frame_interval(const UvcFrame& frame, std::uint32_t interval_100ns) noexcept;
[[nodiscard]] bool uvc_frame_offers_interval(const UvcFrame& frame, std::uint32_t interval_100ns) noexcept;

// Class-specific requests to a VideoStreaming interface (UVC 1.5, A.8 and 4.2.1).
inline constexpr std::uint8_t kUvcRequestTypeSetInterface = 0x21;  // host to device, class, interface
inline constexpr std::uint8_t kUvcRequestTypeGetInterface = 0xa1;  // device to host, class, interface
inline constexpr std::uint8_t kUvcSetCur = 0x01;
inline constexpr std::uint8_t kUvcGetCur = 0x81;
inline constexpr std::uint8_t kUvcGetMin = 0x82;
inline constexpr std::uint8_t kUvcGetMax = 0x83;
inline constexpr std::uint8_t kUvcGetDef = 0x87;
inline constexpr std::uint8_t kUvcVsProbeControl = 0x01;  // wValue = selector << 8
inline constexpr std::uint8_t kUvcVsCommitControl = 0x02;
// The kernel's uvcvideo allows a streaming control 5 s (UVC_CTRL_STREAMING_TIMEOUT): some
// cameras take seconds to answer a probe while they reconfigure their sensor.
inline constexpr unsigned kUvcStreamingControlTimeoutMs = 5000;

// The errors a control channel returns, with libusb's values (libusb_uvc_transport.cpp checks
// them against libusb.h), so that this file needs no libusb.
inline constexpr int kUvcChannelErrorIo = -1;
inline constexpr int kUvcChannelErrorNoDevice = -4;
inline constexpr int kUvcChannelErrorTimeout = -7;
inline constexpr int kUvcChannelErrorPipe = -9;  // the device stalled the request: it refused it
// "LIBUSB_ERROR_PIPE", as libusb_error_name() spells each code; "LIBUSB_ERROR_-42" for others.
[[nodiscard]] std::string uvc_channel_error_name(int code);

// The default control pipe of the device, as far as negotiation needs it.
class UvcControlChannel {
 public:
  virtual ~UvcControlChannel() = default;
  // Bytes transferred (for a GET, the bytes the device answered, into data), or a negative
  // error as above.
  virtual int control_transfer(std::uint8_t request_type, std::uint8_t request, std::uint16_t value,
                               std::uint16_t index, std::span<std::uint8_t> data, unsigned timeout_ms) = 0;
};

struct UvcNegotiation {
  UvcTransportStatus status = UvcTransportStatus::kOk;  // kOk, kNegotiationFailed, kNoDevice or kIoError
  std::string message;                                  // on kOk with an interval other than the one asked for: says so
  UvcProbeCommitBlock committed;                        // what was committed: the device's answer to the probe
  bool interval_changed_by_device = false;
  [[nodiscard]] bool ok() const { return status == UvcTransportStatus::kOk; }
};

// SET_CUR probe with the selection (bmHint: interval fixed), GET_CUR probe, then the answer is
// checked: the whole block answered, format and frame index as asked, an interval the frame
// offers (the device may move it: the result says so), dwMaxVideoFrameSize at least
// frame_bytes, dwMaxPayloadTransferSize above 0; then SET_CUR commit with the device's answer.
// Each failure says which step failed and what the device answered or returned.
[[nodiscard]] UvcNegotiation negotiate_uvc_stream(UvcControlChannel& channel, std::uint8_t streaming_interface,
                                                  std::uint16_t uvc_version_bcd, const UvcStreamSelection& selection,
                                                  std::size_t frame_bytes);

// How the stream's payloads travel. Bulk when the interface's alternate setting 0 has a bulk IN
// endpoint (it streams there and has no other setting to choose). Isochronous otherwise: the
// alternate setting whose IN endpoint moves the fewest bytes per service interval (one
// microframe) among those that move at least dwMaxPayloadTransferSize, as the kernel's
// uvcvideo chooses; refused with the largest offered when none is enough.
struct UvcEndpointChoice {
  UvcTransportStatus status = UvcTransportStatus::kOk;  // kOk or kNotSupported
  std::string message;
  bool isochronous = false;
  std::uint8_t alternate_setting = 0;
  UvcEndpoint endpoint;
  std::uint32_t bytes_per_service_interval = 0;  // isochronous: what one packet slot carries
  [[nodiscard]] bool ok() const { return status == UvcTransportStatus::kOk; }
};

[[nodiscard]] UvcEndpointChoice choose_uvc_alternate_setting(const UvcStreamingInterface& interface,
                                                             std::uint32_t max_payload_transfer_bytes);

}  // namespace respgate::uvc
