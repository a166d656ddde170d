#include "core/camera/camera_model.hpp"

#include <cmath>
#include <numbers>

namespace respgate {

Eigen::Vector2d CameraIntrinsics::distort(const Eigen::Vector2d& xn) const {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d CameraIntrinsics::undistort(const Eigen::Vector2d& xd) const {
  // Fixed-point iteration x = (xd - tangential(x)) / radial(x); converges for the mild
  // distortion of ToF optics. 20 iterations bring the residual far below 1e-6 px.
  Eigen::Vector2d x = xd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = x.squaredNorm();
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2.0 * p1 * x.x() * x.y() + p2 * (r2 + 2.0 * x.x() * x.x());
    const double dy = p1 * (r2 + 2.0 * x.y() * x.y()) + 2.0 * p2 * x.x() * x.y();
    x = Eigen::Vector2d((xd.x() - dx) / radial, (xd.y() - dy) / radial);
  }
  return x;
}

Eigen::Vector2d CameraIntrinsics::project(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d d = distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return {fx * d.x() + cx, fy * d.y() + cy};
}

Eigen::Vector3d CameraIntrinsics::unproject(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d xn = undistort(Eigen::Vector2d((px.x() - cx) / fx, (px.y() - cy) / fy));
  return Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
}

CameraIntrinsics CameraIntrinsics::with_fov(int width, int height, double hfov_deg) {
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * hfov_deg * std::numbers::pi / 180.0);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

CameraIntrinsics binned_intrinsics(const CameraIntrinsics& camera, int factor) {
  if (factor <= 1) return camera;
  CameraIntrinsics b = camera;
  const double f = factor;
  b.width = camera.width / factor;
  b.height = camera.height / factor;
  b.fx = camera.fx / f;
  b.fy = camera.fy / f;
  b.cx = (camera.cx - 0.5 * (f - 1.0)) / f;
  b.cy = (camera.cy - 0.5 * (f - 1.0)) / f;
  return b;
}

}  // namespace respgate
