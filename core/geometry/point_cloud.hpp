#pragma once
// 3-D points of a frame in camera coordinates (mm): ray(u, v) * radial distance.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/camera/frame.hpp"
#include "core/camera/ray_table.hpp"

namespace respgate {

struct PointCloud {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> points;  // undefined where valid == 0
  std::vector<std::uint8_t> valid;
  std::vector<float> distance_mm;  // radial distance, 0 where invalid

  void resize(int w, int h);
  [[nodiscard]] std::size_t index(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
  }
  // Pixels with depth 0 or amplitude below min_amplitude are invalid. Does not allocate once
  // sized to the frame.
  void fill(const Frame& frame, const RayTable& rays, std::uint16_t min_amplitude);
};

}  // namespace respgate
