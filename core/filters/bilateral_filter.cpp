#include "core/filters/bilateral_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace respgate {

BilateralFilter::BilateralFilter(const BilateralParams& params, int width, int height)
    : p_(params),
      width_(width),
      height_(height),
      scratch_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
  p_.radius = std::clamp(p_.radius, 1, BilateralParams::kMaxRadius);
  const int r = p_.radius, side = 2 * r + 1;
  spatial_.resize(static_cast<std::size_t>(side * side));
  const double ss = 2.0 * p_.sigma_spatial_px * p_.sigma_spatial_px;
  for (int y = -r; y <= r; ++y)
    for (int x = -r; x <= r; ++x)
      spatial_[static_cast<std::size_t>((y + r) * side + (x + r))] =
          static_cast<float>(std::exp(-(x * x + y * y) / ss));
  for (int k = 0; k <= kRangeTable; ++k) {
    const double z = 4.0 * static_cast<double>(k) / kRangeTable;  // |delta| / sigma_r
    range_[static_cast<std::size_t>(k)] = k == kRangeTable ? 0.0f : static_cast<float>(std::exp(-0.5 * z * z));
  }
}

double BilateralFilter::flat_noise_factor() const {
  double s = 0.0, s2 = 0.0;
  for (const float w : spatial_) s += w, s2 += static_cast<double>(w) * w;
  return std::sqrt(s2) / s;
}

bool BilateralFilter::apply(Frame& frame) {
  if (frame.width != width_ || frame.height != height_ || frame.depth.size() != scratch_.size()) return false;
  std::copy(frame.depth.begin(), frame.depth.end(), scratch_.begin());
  // |delta| in LSB -> table index.
  const float to_index =
      static_cast<float>(static_cast<double>(frame.depth_unit_mm) * kRangeTable / (4.0 * p_.sigma_range_mm));
  const int r = p_.radius, side = 2 * r + 1;
  const std::uint16_t* in = scratch_.data();
  std::uint16_t* out = frame.depth.data();
  const auto w = static_cast<std::size_t>(width_);
  for (int v = 0; v < height_; ++v) {
    const int v0 = std::max(v - r, 0), v1 = std::min(v + r, height_ - 1);
    for (int u = 0; u < width_; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + static_cast<std::size_t>(u);
      const int c = in[i];
      if (c == 0) continue;
      const int u0 = std::max(u - r, 0), u1 = std::min(u + r, width_ - 1);
      float sw = 0.0f, swd = 0.0f;
      for (int y = v0; y <= v1; ++y) {
        const std::uint16_t* row = in + static_cast<std::size_t>(y) * w;
        const float* ws = spatial_.data() + static_cast<std::size_t>((y - v + r) * side);
        for (int x = u0; x <= u1; ++x) {
          const int d = row[x];
          if (d == 0) continue;
          const float k = static_cast<float>(std::abs(d - c)) * to_index;
          if (k >= static_cast<float>(kRangeTable)) continue;
          const float wt = ws[x - u + r] * range_[static_cast<std::size_t>(k + 0.5f)];
          sw += wt;
          swd += wt * static_cast<float>(d - c);  // relative to the centre: float keeps its precision
        }
      }
      // sw >= 1 (the centre itself).
      const float val = static_cast<float>(c) + swd / sw;
      out[i] = static_cast<std::uint16_t>(std::clamp(std::lround(val), 1L, 65535L));
    }
  }
  return true;
}

}  // namespace respgate
