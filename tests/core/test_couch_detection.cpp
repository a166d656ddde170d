#include <catch2/catch.hpp>

#include <cmath>

#include "core/couch_detection.hpp"
#include "synthetic_scene.hpp"

using namespace respgate;

namespace {
double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}
}  // namespace

TEST_CASE("a tilted noisy plane is found within 0.5 degrees and 1 mm") {
  for (const double tilt : {0.0, 7.0, 15.0}) {
    test::SyntheticScene scene;
    scene.tilt_deg = tilt;
    scene.roll_deg = 4.0;
    scene.noise_mm = 8.0;
    // Something on the plane that is not the plane.
    scene.has_box = true;
    scene.box = {{-150, -120, 0}, {150, 120, 180}};
    Frame frame;
    scene.render(frame);
    const RayTable rays(scene.intrinsics);
    PointCloud cloud;
    cloud.fill(frame, rays, 1);
    CouchDetector detector;
    const auto found = detector.detect(cloud, frame);
    REQUIRE(found);
    const Plane truth = scene.couch_plane_in_camera();
    const double err_deg = angle_deg(found->fit.plane.normal, truth.normal);
    const double err_mm = std::abs(found->fit.plane.offset - truth.offset);
    INFO("tilt " << tilt << " deg: normal error " << err_deg << " deg, distance error " << err_mm << " mm, rms "
                 << found->fit.rms_mm << " mm");
    CHECK(err_deg < 0.5);
    CHECK(err_mm < 1.0);
    // The box top is a plane too, but smaller: it must not win.
    CHECK(found->fit.rms_mm < 12.0);
  }
}

TEST_CASE("no plane is reported in a frame without valid pixels") {
  test::SyntheticScene scene;
  Frame frame;
  scene.render(frame);
  std::fill(frame.depth.begin(), frame.depth.end(), std::uint16_t{0});
  const RayTable rays(scene.intrinsics);
  PointCloud cloud;
  cloud.fill(frame, rays, 1);
  CouchDetector detector;
  CHECK_FALSE(detector.detect(cloud, frame));
}
