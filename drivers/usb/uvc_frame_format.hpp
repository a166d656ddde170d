#pragma once
// What one UVC frame of a ToF camera holds: how many bytes, and how the depth (Z16) and, where
// the camera sends one, the amplitude (Y16) image are laid out in them. The assembler needs the
// byte count only; the layout travels with each frame to the layer that splits it into images.
#include <cstddef>
#include <cstdint>

namespace respgate::uvc {

enum class UvcPixelLayout : std::uint8_t {
  kDepthZ16,                      // width x height 16-bit depths
  kDepthThenAmplitudeY16,         // the depth image, then the amplitude image (two stacked planes)
  kDepthAmplitudeInterleavedY16,  // per pixel: 16-bit depth, then 16-bit amplitude
};

struct UvcFrameFormat {
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  UvcPixelLayout layout = UvcPixelLayout::kDepthZ16;

  [[nodiscard]] std::size_t bytes_per_pixel() const { return layout == UvcPixelLayout::kDepthZ16 ? 2 : 4; }
  [[nodiscard]] std::size_t frame_bytes() const {
    return static_cast<std::size_t>(width_px) * height_px * bytes_per_pixel();
  }
};

}  // namespace respgate::uvc
