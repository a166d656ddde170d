#pragma once
// One UVC payload as the camera sends it: a payload header, then image bytes (UVC 1.5, section
// 2.4.3.3 "Video and Still Image Payload Headers"). parse_uvc_payload() reads the header and
// says, by a status of its own, what is wrong with a payload it cannot trust. Called once per USB
// packet (isochronous) or transfer (bulk): it allocates nothing, throws nothing, logs nothing.
#include <cstddef>
#include <cstdint>
#include <span>

namespace respgate::uvc {

enum class UvcPayloadStatus : std::uint8_t {
  kOk,
  kEmptyTransfer,              // 0 bytes: no header at all (an isochronous packet with nothing to send)
  kTruncatedHeader,            // 1 byte: not even bHeaderLength and bmHeaderInfo
  kHeaderLengthTooSmall,       // bHeaderLength 0 or 1: it counts itself and bmHeaderInfo
  kHeaderLengthBeyondPayload,  // bHeaderLength larger than the bytes received
  kEndOfHeaderMissing,         // bmHeaderInfo's EOH bit clear: no header field this parser knows follows
  kHeaderTooShortForFields,    // bHeaderLength shorter than the PTS and SCR its flags announce
  kHeaderExtensionRefused,     // bytes after PTS/SCR, and the policy is kStrict
};
inline constexpr std::size_t kUvcPayloadStatusCount = 8;

// Bytes after the standard fields inside bHeaderLength: the specification defines none, but some
// depth cameras put vendor metadata there. kAcceptExtension hands them out as header_extension.
enum class UvcHeaderPolicy : std::uint8_t { kAcceptExtension, kStrict };

// bmHeaderInfo (BFH[0]) bits.
inline constexpr std::uint8_t kUvcFrameId = 1u << 0;
inline constexpr std::uint8_t kUvcEndOfFrame = 1u << 1;
inline constexpr std::uint8_t kUvcHasPresentationTime = 1u << 2;
inline constexpr std::uint8_t kUvcHasSourceClock = 1u << 3;
inline constexpr std::uint8_t kUvcReserved = 1u << 4;
inline constexpr std::uint8_t kUvcStillImage = 1u << 5;
inline constexpr std::uint8_t kUvcError = 1u << 6;
inline constexpr std::uint8_t kUvcEndOfHeader = 1u << 7;

inline constexpr std::size_t kUvcMinHeaderBytes = 2;
inline constexpr std::size_t kUvcPresentationTimeBytes = 4;
inline constexpr std::size_t kUvcSourceClockBytes = 6;

// Source Clock Reference: the device clock (dwClockFrequency ticks) when the payload was sent,
// and the USB SOF (1 ms frame) counter at that moment; the SOF counter has 11 bits.
struct UvcSourceClock {
  std::uint32_t source_time_clock_ticks = 0;
  std::uint16_t sof_counter = 0;
};

struct UvcPayload {
  UvcPayloadStatus status = UvcPayloadStatus::kEmptyTransfer;
  std::uint8_t header_length_bytes = 0;
  std::uint8_t header_info = 0;  // bmHeaderInfo as received
  bool frame_id = false;
  bool end_of_frame = false;
  bool still_image = false;
  bool error = false;
  bool has_presentation_time = false;
  bool has_source_clock = false;
  // Device clock when capture of the frame began (exposure), in dwClockFrequency ticks.
  std::uint32_t presentation_time_ticks = 0;
  UvcSourceClock source_clock;
  std::span<const std::uint8_t> header_extension;  // empty unless the status is kOk
  std::span<const std::uint8_t> data;              // the image bytes; empty unless kOk

  [[nodiscard]] bool ok() const { return status == UvcPayloadStatus::kOk; }
};

// bytes: one payload exactly (a packet's actual length, not its buffer's size).
[[nodiscard]] UvcPayload parse_uvc_payload(std::span<const std::uint8_t> bytes,
                                           UvcHeaderPolicy policy = UvcHeaderPolicy::kAcceptExtension) noexcept;

// The header length the flags call for: 2, plus 4 with PTS, plus 6 with SCR.
[[nodiscard]] std::size_t uvc_standard_header_bytes(std::uint8_t header_info) noexcept;

[[nodiscard]] const char* to_string(UvcPayloadStatus status) noexcept;

}  // namespace respgate::uvc
