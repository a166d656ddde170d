#pragma once
// What one UVC frame of a ToF camera holds: how many bytes, and how the depth (Z16) and, where
// the camera sends one, the amplitude (Y16) image are laid out in them, or the raw correlation
// samples of a camera that leaves the ToF decode to the host. The assembler needs the byte count
// only; the layout travels with each frame to the layer that splits it into images. Every 16-bit
// value is little endian, as UVC sends it.
#include <cstddef>
#include <cstdint>

namespace respgate::uvc {

enum class UvcPixelLayout : std::uint8_t {
  kDepthZ16,                      // width x height 16-bit depths
  kDepthThenAmplitudeY16,         // the depth image, then the amplitude image (two stacked planes)
  kDepthAmplitudeInterleavedY16,  // per pixel: 16-bit depth, then 16-bit amplitude
  // Four stacked planes of width x height 16-bit correlation samples, c0, c1, c2, c3 (at 0, 90,
  // 180, 270 degrees of the modulation, as core/camera/raw_phase_frame.hpp): 8 bytes a pixel.
  // The modulation frequency is not in the stream; it comes with the source's configuration.
  kRawCorrelationPlanes16,
};

struct UvcFrameFormat {
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  UvcPixelLayout layout = UvcPixelLayout::kDepthZ16;

  [[nodiscard]] std::size_t bytes_per_pixel() const {
    switch (layout) {
      case UvcPixelLayout::kDepthZ16: return 2;
      case UvcPixelLayout::kDepthThenAmplitudeY16:
      case UvcPixelLayout::kDepthAmplitudeInterleavedY16: return 4;
      case UvcPixelLayout::kRawCorrelationPlanes16: return 8;
    }
    return 0;  // not a layout: the assembler refuses a format of 0 bytes
  }
  [[nodiscard]] std::size_t frame_bytes() const {
    return static_cast<std::size_t>(width_px) * height_px * bytes_per_pixel();
  }
};

// For messages and describe(): what the layout holds, in words.
[[nodiscard]] inline const char* to_string(UvcPixelLayout layout) noexcept {
  switch (layout) {
    case UvcPixelLayout::kDepthZ16: return "Z16 depth";
    case UvcPixelLayout::kDepthThenAmplitudeY16: return "Z16 depth + Y16 amplitude planes";
    case UvcPixelLayout::kDepthAmplitudeInterleavedY16: return "Z16 depth + Y16 amplitude interleaved";
    case UvcPixelLayout::kRawCorrelationPlanes16: return "raw correlation c0..c3 planes (16-bit)";
  }
  return "unknown layout";
}

}  // namespace respgate::uvc
