#include "core/filters/mean_filter.hpp"

#include <algorithm>
#include <cmath>

namespace respgate {

MeanFilter::MeanFilter(const MeanFilterParams& params, int width, int height)
    : p_(params), width_(width), height_(height),
      scratch_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {}

bool MeanFilter::apply(Frame& frame) {
  if (frame.width != width_ || frame.height != height_ || frame.depth.size() != scratch_.size()) return false;
  std::copy(frame.depth.begin(), frame.depth.end(), scratch_.begin());
  const double edge_lsb = std::floor(p_.edge_mm / static_cast<double>(frame.depth_unit_mm));
  const int edge = edge_lsb >= 65535.0 ? 65535 : static_cast<int>(std::max(edge_lsb, 0.0));
  const int r = p_.radius;
  const std::uint16_t* in = scratch_.data();
  std::uint16_t* out = frame.depth.data();
  const auto w = static_cast<std::size_t>(width_);
  for (int v = 0; v < height_; ++v) {
    const int v0 = std::max(v - r, 0), v1 = std::min(v + r, height_ - 1);
    for (int u = 0; u < width_; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + static_cast<std::size_t>(u);
      const int c = in[i];
      if (c == 0) continue;  // invalid stays invalid (out[i] is already 0)
      const int u0 = std::max(u - r, 0), u1 = std::min(u + r, width_ - 1);
      std::uint32_t sum = 0, count = 0;
      for (int y = v0; y <= v1; ++y) {
        const std::uint16_t* row = in + static_cast<std::size_t>(y) * w;
        for (int x = u0; x <= u1; ++x) {
          // Branch-free: |d - c| <= edge as one unsigned compare; invalid (0) never counts.
          const int d = row[x];
          const std::uint32_t ok = (d != 0) & (static_cast<std::uint32_t>(d - c + edge) <= static_cast<std::uint32_t>(2 * edge));
          sum += ok * static_cast<std::uint32_t>(d);
          count += ok;
        }
      }
      // count >= 1 (the centre itself); rounded to the nearest LSB, never 0.
      out[i] = static_cast<std::uint16_t>((sum + count / 2) / count);
    }
  }
  return true;
}

}  // namespace respgate
