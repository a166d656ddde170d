#include "core/filters/invalid_mask.hpp"

#include <cmath>

namespace respgate {

std::size_t InvalidMaskFilter::apply(Frame& frame) const {
  // The range in depth LSB: d * unit in [min, max]  <=>  d in [ceil(min/unit), floor(max/unit)].
  const double unit = static_cast<double>(frame.depth_unit_mm);
  const double lo = std::ceil(p_.min_depth_mm / unit);
  const double hi = std::floor(p_.max_depth_mm / unit);
  const std::uint32_t lo_u = lo <= 1.0 ? 1U : lo >= 65536.0 ? 65536U : static_cast<std::uint32_t>(lo);
  const std::uint32_t hi_u = hi >= 65535.0 ? 65535U : hi < 0.0 ? 0U : static_cast<std::uint32_t>(hi);
  const std::size_t n = frame.pixel_count();
  std::uint16_t* depth = frame.depth.data();
  const std::uint16_t* amp = frame.amplitude.data();
  std::size_t removed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t d = depth[i];
    if (d == 0) continue;
    const std::uint16_t a = amp[i];
    if (a < p_.min_amplitude || a >= p_.saturation_amplitude || d < lo_u || d > hi_u) {
      depth[i] = 0;
      ++removed;
    }
  }
  return removed;
}

}  // namespace respgate
