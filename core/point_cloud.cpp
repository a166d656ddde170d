#include "core/point_cloud.hpp"

namespace respgate {

void PointCloud::resize(int w, int h) {
  width = w;
  height = h;
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  points.resize(n);
  valid.resize(n);
  distance_mm.resize(n);
}

void PointCloud::fill(const Frame& frame, const RayTable& rays, std::uint16_t min_amplitude) {
  if (frame.width != width || frame.height != height) resize(frame.width, frame.height);
  const std::size_t n = points.size();
  const float unit = frame.depth_unit_mm;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t d = frame.depth[i];
    const bool ok = d != 0 && frame.amplitude[i] >= min_amplitude;
    valid[i] = ok ? 1 : 0;
    const float dist = ok ? static_cast<float>(d) * unit : 0.0f;
    distance_mm[i] = dist;
    points[i] = rays.ray(i) * dist;
  }
}

}  // namespace respgate
