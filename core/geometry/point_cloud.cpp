#include "core/geometry/point_cloud.hpp"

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
  // Raw pointers: valid is u8, which may alias anything, so through the vectors every
  // iteration would reload their data pointers.
  const std::uint16_t* const depth = frame.depth.data();
  const std::uint16_t* const amplitude = frame.amplitude.data();
  const Eigen::Vector3f* const ray = &rays.ray(std::size_t{0});
  std::uint8_t* const ok_out = valid.data();
  float* const dist_out = distance_mm.data();
  Eigen::Vector3f* const point_out = points.data();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t d = depth[i];
    const bool ok = d != 0 && amplitude[i] >= min_amplitude;
    ok_out[i] = ok ? 1 : 0;
    const float dist = ok ? static_cast<float>(d) * unit : 0.0f;
    dist_out[i] = dist;
    point_out[i] = ray[i] * dist;
  }
}

}  // namespace respgate
