#include "core/filters/invalid_mask.hpp"

#include <cmath>

namespace respgate {

InvalidMaskRule InvalidMaskRule::of(const InvalidMaskParams& params, float depth_unit_mm) {
  // The range in depth LSB: d * unit in [min, max]  <=>  d in [ceil(min/unit), floor(max/unit)].
  const double unit = static_cast<double>(depth_unit_mm);
  const double lo = std::ceil(params.min_depth_mm / unit);
  const double hi = std::floor(params.max_depth_mm / unit);
  InvalidMaskRule rule;
  rule.min_amplitude = params.min_amplitude;
  rule.saturation_amplitude = params.saturation_amplitude;
  rule.min_depth_lsb = lo <= 1.0 ? 1U : lo >= 65536.0 ? 65536U : static_cast<std::uint32_t>(lo);
  rule.max_depth_lsb = hi >= 65535.0 ? 65535U : hi < 0.0 ? 0U : static_cast<std::uint32_t>(hi);
  return rule;
}

std::size_t InvalidMaskFilter::apply(Frame& frame) const {
  const InvalidMaskRule rule = InvalidMaskRule::of(p_, frame.depth_unit_mm);
  const std::size_t n = frame.pixel_count();
  std::uint16_t* depth = frame.depth.data();
  const std::uint16_t* amp = frame.amplitude.data();
  std::size_t removed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t d = depth[i];
    if (d == 0) continue;
    if (!rule.keeps(d, amp[i])) {
      depth[i] = 0;
      ++removed;
    }
  }
  return removed;
}

}  // namespace respgate
