#pragma once
// The byte stream both the UVC fuzz target and its seed writer speak: a format byte, then
// records. A record is a length byte and that many payload bytes; two length values are
// transport events instead (a stall, a disconnect). A cut-off last record is a shorter payload.
#include <cstddef>
#include <cstdint>

#include "drivers/usb/uvc_frame_format.hpp"

namespace respgate::uvc::fuzz {

inline constexpr std::uint8_t kTransportGapRecord = 0xFF;
inline constexpr std::uint8_t kDisconnectRecord = 0xFE;

// Frames of 1..8 x 1..4 pixels in each layout: small enough that inputs of a few hundred bytes
// complete frames, and oversize them.
inline UvcFrameFormat format_from_byte(std::uint8_t b) {
  UvcFrameFormat f;
  f.width_px = 1u + (b & 7u);
  f.height_px = 1u + ((b >> 3) & 3u);
  f.layout = static_cast<UvcPixelLayout>((b >> 5) % 3u);
  return f;
}

}  // namespace respgate::uvc::fuzz
