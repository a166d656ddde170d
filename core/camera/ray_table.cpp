#include "core/camera/ray_table.hpp"

namespace respgate {

RayTable::RayTable(const CameraIntrinsics& intrinsics)
    : intrinsics_(intrinsics), width_(intrinsics.width), height_(intrinsics.height) {
  rays_.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
  for (int v = 0; v < height_; ++v)
    for (int u = 0; u < width_; ++u)
      rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u)] =
          intrinsics_.unproject(Eigen::Vector2d(u, v)).cast<float>();
}

}  // namespace respgate
