#pragma once
// Builds UVC payloads byte by byte as a camera would send them (UVC 1.5, 2.4.3.3), so that the
// tests state the header they mean in fields, not in hex.
#include <cstdint>
#include <optional>
#include <vector>

#include "drivers/usb/uvc_payload.hpp"

namespace respgate::uvc::test {

struct PayloadSpec {
  bool frame_id = false;
  bool end_of_frame = false;
  bool error = false;
  bool still_image = false;
  bool end_of_header = true;
  std::optional<std::uint32_t> presentation_time_ticks;
  std::optional<UvcSourceClock> source_clock;
  std::vector<std::uint8_t> extension;  // vendor bytes after the standard fields
  std::optional<std::uint8_t> header_length_override;
  std::vector<std::uint8_t> data;
};

inline void put_u32_le(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

inline std::vector<std::uint8_t> build_payload(const PayloadSpec& spec) {
  std::uint8_t info = 0;
  if (spec.frame_id) info |= kUvcFrameId;
  if (spec.end_of_frame) info |= kUvcEndOfFrame;
  if (spec.presentation_time_ticks) info |= kUvcHasPresentationTime;
  if (spec.source_clock) info |= kUvcHasSourceClock;
  if (spec.still_image) info |= kUvcStillImage;
  if (spec.error) info |= kUvcError;
  if (spec.end_of_header) info |= kUvcEndOfHeader;
  std::vector<std::uint8_t> out{0, info};
  if (spec.presentation_time_ticks) put_u32_le(out, *spec.presentation_time_ticks);
  if (spec.source_clock) {
    put_u32_le(out, spec.source_clock->source_time_clock_ticks);
    out.push_back(static_cast<std::uint8_t>(spec.source_clock->sof_counter));
    out.push_back(static_cast<std::uint8_t>(spec.source_clock->sof_counter >> 8));
  }
  out.insert(out.end(), spec.extension.begin(), spec.extension.end());
  out[0] = spec.header_length_override ? *spec.header_length_override : static_cast<std::uint8_t>(out.size());
  out.insert(out.end(), spec.data.begin(), spec.data.end());
  return out;
}

// n bytes counting up from first (wrapping at 256): data whose place in the frame can be checked.
inline std::vector<std::uint8_t> counting_bytes(std::size_t n, std::size_t first = 0) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(first + i);
  return v;
}

}  // namespace respgate::uvc::test
