#pragma once
// Pixel binning: each block of factor x factor camera pixels becomes one pixel before the other
// filters, so that a camera with many more pixels than the breathing signals need (640x480:
// 1.8 mm between pixels at 1 m) is processed at the cost of a smaller one. A binned pixel is
// the mean of its block's valid pixels (the invalid-pixel mask's rule, applied here at the
// camera's resolution), rounded to the nearest LSB:
//   - invalid when fewer than half of the block is valid (a lone pixel among dark ones is
//     noise, not surface),
//   - invalid when its valid depths spread more than edge_mm (an occluding edge: their mean
//     would be a flying pixel between foreground and background),
//   - its amplitude the mean of the valid pixels' (of all pixels when none is valid).
// The mean of radial distances over a block is the distance along its centre ray to second
// order for a smooth surface; the camera model of the binned image is binned_intrinsics().
// A trailing row or column that does not fill a block is dropped. No allocation.
#include <cstddef>
#include <cstdint>

#include "core/camera/camera_model.hpp"
#include "core/camera/frame.hpp"
#include "core/filters/invalid_mask.hpp"

namespace respgate {

struct BinningParams {
  static constexpr int kAuto = 0;
  static constexpr int kMaxFactor = 4;
  // 1: none; 2..kMaxFactor: that block size; kAuto: 2 for cameras with more than
  // kAutoBinningAbovePixels pixels, else none.
  int factor = kAuto;
  double edge_mm = 30.0;  // as the mean filter's edge threshold

  bool operator==(const BinningParams&) const = default;
};

// 320x240: the largest image processed unbinned in the real-time budget with room to spare
// (3.0 ms a frame; 640x480 unbinned takes 12 ms: bench_stages).
inline constexpr long kAutoBinningAbovePixels = 320L * 240L;

// The block size for a camera of width x height pixels (kAuto resolved).
[[nodiscard]] int binning_factor(const BinningParams& params, int width, int height);

class FrameBinner {
 public:
  FrameBinner(int factor, double edge_mm, const InvalidMaskParams& mask);
  // out (already sized width / factor x height / factor) = in binned; returns the number of
  // valid pixels of in that the mask invalidated. seq, times, unit and truth are copied.
  std::size_t apply(const Frame& in, Frame& out) const;

 private:
  int factor_;
  double edge_mm_;
  InvalidMaskParams mask_;
};

}  // namespace respgate
