#pragma once
// One unit ray per pixel with the lens distortion inverted, computed once per camera.
// A pixel's 3-D point (camera coordinates, mm) is then ray(u, v) * radial_distance_mm.
#include <vector>

#include <Eigen/Core>

#include "core/camera/camera_model.hpp"

namespace respgate {

class RayTable {
 public:
  explicit RayTable(const CameraIntrinsics& intrinsics);

  [[nodiscard]] const Eigen::Vector3f& ray(int u, int v) const {
    return rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u)];
  }
  [[nodiscard]] const Eigen::Vector3f& ray(std::size_t index) const { return rays_[index]; }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] const CameraIntrinsics& intrinsics() const { return intrinsics_; }

 private:
  CameraIntrinsics intrinsics_;
  int width_;
  int height_;
  std::vector<Eigen::Vector3f> rays_;
};

}  // namespace respgate
