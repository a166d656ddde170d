#include "drivers/usb/uvc_payload.hpp"

namespace respgate::uvc {
namespace {

// USB is little endian; read byte by byte so that alignment and host order never matter.
std::uint32_t read_u32_le(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

std::uint16_t read_u16_le(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | p[1] << 8); }

constexpr std::uint16_t kSofCounterMask = 0x07FF;

UvcPayload rejected(UvcPayload payload, UvcPayloadStatus status) {
  payload.status = status;
  return payload;
}

void read_flags(std::uint8_t info, UvcPayload& out) {
  out.header_info = info;
  out.frame_id = (info & kUvcFrameId) != 0;
  out.end_of_frame = (info & kUvcEndOfFrame) != 0;
  out.has_presentation_time = (info & kUvcHasPresentationTime) != 0;
  out.has_source_clock = (info & kUvcHasSourceClock) != 0;
  out.still_image = (info & kUvcStillImage) != 0;
  out.error = (info & kUvcError) != 0;
}

}  // namespace

std::size_t uvc_standard_header_bytes(std::uint8_t header_info) noexcept {
  std::size_t bytes = kUvcMinHeaderBytes;
  if (header_info & kUvcHasPresentationTime) bytes += kUvcPresentationTimeBytes;
  if (header_info & kUvcHasSourceClock) bytes += kUvcSourceClockBytes;
  return bytes;
}

UvcPayload parse_uvc_payload(std::span<const std::uint8_t> bytes, UvcHeaderPolicy policy) noexcept {
  UvcPayload out;
  if (bytes.empty()) return rejected(out, UvcPayloadStatus::kEmptyTransfer);
  if (bytes.size() < kUvcMinHeaderBytes) return rejected(out, UvcPayloadStatus::kTruncatedHeader);
  out.header_length_bytes = bytes[0];
  read_flags(bytes[1], out);
  const std::size_t header_bytes = out.header_length_bytes;
  if (header_bytes < kUvcMinHeaderBytes) return rejected(out, UvcPayloadStatus::kHeaderLengthTooSmall);
  if (header_bytes > bytes.size()) return rejected(out, UvcPayloadStatus::kHeaderLengthBeyondPayload);
  if ((out.header_info & kUvcEndOfHeader) == 0) return rejected(out, UvcPayloadStatus::kEndOfHeaderMissing);
  const std::size_t standard_bytes = uvc_standard_header_bytes(out.header_info);
  if (header_bytes < standard_bytes) return rejected(out, UvcPayloadStatus::kHeaderTooShortForFields);
  if (header_bytes > standard_bytes && policy == UvcHeaderPolicy::kStrict) {
    return rejected(out, UvcPayloadStatus::kHeaderExtensionRefused);
  }

  // PTS, when present, comes first after bmHeaderInfo; SCR follows it (or takes its place).
  std::size_t offset = kUvcMinHeaderBytes;
  if (out.has_presentation_time) {
    out.presentation_time_ticks = read_u32_le(&bytes[offset]);
    offset += kUvcPresentationTimeBytes;
  }
  if (out.has_source_clock) {
    out.source_clock.source_time_clock_ticks = read_u32_le(&bytes[offset]);
    out.source_clock.sof_counter = static_cast<std::uint16_t>(read_u16_le(&bytes[offset + 4]) & kSofCounterMask);
    offset += kUvcSourceClockBytes;
  }
  out.header_extension = bytes.subspan(offset, header_bytes - offset);
  out.data = bytes.subspan(header_bytes);
  out.status = UvcPayloadStatus::kOk;
  return out;
}

const char* to_string(UvcPayloadStatus status) noexcept {
  switch (status) {
    case UvcPayloadStatus::kOk: return "ok";
    case UvcPayloadStatus::kEmptyTransfer: return "empty transfer (no payload header)";
    case UvcPayloadStatus::kTruncatedHeader: return "truncated header (1 byte)";
    case UvcPayloadStatus::kHeaderLengthTooSmall: return "bHeaderLength below 2";
    case UvcPayloadStatus::kHeaderLengthBeyondPayload: return "bHeaderLength beyond the payload";
    case UvcPayloadStatus::kEndOfHeaderMissing: return "end-of-header bit (EOH) clear";
    case UvcPayloadStatus::kHeaderTooShortForFields: return "bHeaderLength too short for the PTS/SCR flags";
    case UvcPayloadStatus::kHeaderExtensionRefused: return "header longer than PTS/SCR (strict policy)";
  }
  return "unknown payload status";
}

}  // namespace respgate::uvc
