#pragma once
// Bilateral filter of the depth: each valid pixel becomes the weighted mean of the valid
// pixels in its (2 radius + 1)^2 window, with weight
//   w = exp(-(du^2 + dv^2) / (2 sigma_spatial_px^2)) * exp(-(d - d_centre)^2 / (2 sigma_range_mm^2)).
// Flat noise is smoothed like a Gaussian blur (sigma reduced by sqrt(sum w^2) / sum w of
// the spatial weights when sigma_range_mm is well above the noise); across a depth step of
// many sigma_range_mm the range weight vanishes, so edges stay sharp. Range weights come
// from a table over [0, 4 sigma_range_mm] (beyond it the weight is taken as 0, e^-8 = 3e-4),
// spatial weights from a table per window offset; both are built at construction.
// Invalid pixels (depth 0) neither contribute nor change. Amplitude is not changed. In place
// through a scratch copy sized at construction: no allocation.
#include <array>
#include <cstdint>
#include <vector>

#include "core/camera/frame.hpp"

namespace respgate {

struct BilateralParams {
  bool enabled = false;
  int radius = 2;                 // window (2 radius + 1)^2: 2 = 5x5 (at most kMaxRadius)
  double sigma_spatial_px = 1.5;  // spatial Gaussian, pixels
  double sigma_range_mm = 12.0;   // range Gaussian, mm: about twice the surface noise sigma
  static constexpr int kMaxRadius = 7;

  bool operator==(const BilateralParams&) const = default;
};

class BilateralFilter {
 public:
  BilateralFilter(const BilateralParams& params, int width, int height);
  // The frame must have the size given at construction (otherwise nothing is done and
  // false is returned).
  bool apply(Frame& frame);
  // sqrt(sum w^2) / sum w of the spatial weights: the noise reduction on flat, fully valid
  // surfaces when sigma_range_mm is well above the noise.
  [[nodiscard]] double flat_noise_factor() const;

 private:
  static constexpr int kRangeTable = 1024;
  BilateralParams p_;
  int width_, height_;
  std::vector<std::uint16_t> scratch_;
  std::vector<float> spatial_;                  // (2r+1)^2, row-major
  std::array<float, kRangeTable + 1> range_{};  // weight at |delta| = k / kRangeTable * 4 sigma_r
};

}  // namespace respgate
