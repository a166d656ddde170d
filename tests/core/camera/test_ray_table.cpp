#include <catch2/catch.hpp>

#include "core/camera/ray_table.hpp"

using namespace respgate;

TEST_CASE("every ray reprojects to its pixel within 0.01 px, with lens distortion") {
  CameraIntrinsics c = CameraIntrinsics::with_fov(200, 200, 40.0);
  c.k1 = -0.08;
  c.k2 = 0.02;
  c.k3 = -0.001;
  c.p1 = 0.0008;
  c.p2 = -0.0005;
  const RayTable rays(c);
  double worst_px = 0.0;
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const Eigen::Vector3f& r = rays.ray(u, v);
      REQUIRE(std::abs(r.norm() - 1.0f) < 1e-5f);
      const Eigen::Vector2d px = c.project(r.cast<double>() * 1234.5);
      worst_px = std::max(worst_px, (px - Eigen::Vector2d(u, v)).norm());
    }
  INFO("worst reprojection error " << worst_px << " px");
  CHECK(worst_px < 0.01);
}

TEST_CASE("distortion moves corner rays: the table is not the pinhole model") {
  CameraIntrinsics pinhole = CameraIntrinsics::with_fov(64, 48, 40.0);
  CameraIntrinsics distorted = pinhole;
  distorted.k1 = -0.1;
  const RayTable a(pinhole), b(distorted);
  CHECK((a.ray(0, 0) - b.ray(0, 0)).norm() > 1e-3f);
  CHECK((a.ray(32, 24) - b.ray(32, 24)).norm() < 1e-3f);  // near the principal point
}
