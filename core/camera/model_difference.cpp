#include "core/camera/model_difference.hpp"

#include <algorithm>

namespace respgate {
namespace {

// The distortion's displacement at pixel p: p minus where p would be without distortion.
Eigen::Vector2d distortion_displacement_px(const CameraIntrinsics& k, const Eigen::Vector2d& p) {
  const Eigen::Vector2d xn = k.undistort(Eigen::Vector2d((p.x() - k.cx) / k.fx, (p.y() - k.cy) / k.fy));
  return p - Eigen::Vector2d(k.fx * xn.x() + k.cx, k.fy * xn.y() + k.cy);
}

}  // namespace

ModelDifference model_difference(const CameraIntrinsics& a, const CameraIntrinsics& b, int step_px,
                                 double within_radius_px) {
  ModelDifference d;
  const int step = std::max(step_px, 1);
  const auto visit = [&](int u, int v) {
    const Eigen::Vector2d p(u, v);
    if (within_radius_px > 0.0 && (p - Eigen::Vector2d(a.cx, a.cy)).norm() > within_radius_px) return;
    d.max_ray_px = std::max(d.max_ray_px, (p - b.project(a.unproject(p))).norm());
    d.max_distortion_px =
        std::max(d.max_distortion_px, (distortion_displacement_px(a, p) - distortion_displacement_px(b, p)).norm());
  };
  for (int v = 0;; v = std::min(v + step, a.height - 1)) {
    for (int u = 0;; u = std::min(u + step, a.width - 1)) {
      visit(u, v);
      if (u == a.width - 1) break;
    }
    if (v == a.height - 1) break;
  }
  return d;
}

}  // namespace respgate
