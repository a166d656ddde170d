#include <catch2/catch.hpp>

#include <cmath>

#include "core/scene/couch_detection.hpp"
#include "tests/support/synthetic_scene.hpp"

using namespace respgate;

namespace {
double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}
// Renders the scene and runs the detector on it (the detector keeps its diagnostics).
std::optional<CouchDetection> detect_in(const test::SyntheticScene& scene, CouchDetector& detector) {
  Frame frame;
  scene.render(frame);
  const RayTable rays(scene.intrinsics);
  PointCloud cloud;
  cloud.fill(frame, rays, 1);
  return detector.detect(cloud, frame);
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
    CouchDetector detector;
    const auto found = detect_in(scene, detector);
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

TEST_CASE("the couch is found when the floor beside it is the largest plane in view") {
  // World Z = 0 is the floor here; the couch is a 530 mm wide slab 900 mm above it, and a wide
  // lens sees far more floor than couch. A patient-sized block lies on the couch.
  test::SyntheticScene scene;
  scene.intrinsics = CameraIntrinsics::with_fov(200, 200, 70.0);
  scene.camera_height_mm = 2200.0;
  scene.noise_mm = 5.0;
  scene.tilt_deg = 3.0;
  scene.extra_boxes = {{{-2000, -265, 0}, {2000, 265, 900}},    // couch
                       {{-250, -170, 900}, {300, 170, 1110}}};  // patient
  CouchDetector detector;
  const auto found = detect_in(scene, detector);
  REQUIRE(found);
  Plane couch = scene.couch_plane_in_camera();
  couch.offset = scene.camera_height_mm - 900.0;
  INFO("found offset " << found->fit.plane.offset << " mm from " << found->candidates << " candidates:\n"
                       << detector.describe_candidates());
  CHECK(angle_deg(found->fit.plane.normal, couch.normal) < 0.5);
  CHECK(std::abs(found->fit.plane.offset - couch.offset) < 2.0);
}

TEST_CASE("a flat torso top larger and brighter than the visible couch is not taken for the couch") {
  // A wide flat block (a torso with a nearly planar top) covers most of the couch; the couch
  // shows only as strips beside it and beyond its ends. No floor in view.
  test::SyntheticScene scene;
  scene.noise_mm = 6.0;
  scene.tilt_deg = 2.0;
  scene.has_box = true;
  scene.box = {{-330, -200, 0}, {330, 200, 230}};
  CouchDetector detector;
  const auto found = detect_in(scene, detector);
  REQUIRE(found);
  const Plane truth = scene.couch_plane_in_camera();
  INFO("found offset " << found->fit.plane.offset << " mm (couch " << truth.offset << ", block top "
                       << truth.offset - 230.0 << ") from " << found->candidates << " candidates:\n"
                       << detector.describe_candidates());
  CHECK(angle_deg(found->fit.plane.normal, truth.normal) < 0.5);
  CHECK(std::abs(found->fit.plane.offset - truth.offset) < 1.5);
}

#include "core/scene/couch_monitor.hpp"

TEST_CASE("couch re-check: a still couch passes, a lowered or tilted couch is reported moved") {
  test::SyntheticScene scene;
  scene.noise_mm = 6.0;
  scene.has_box = true;
  scene.box = {{-250, -170, 0}, {300, 170, 210}};
  const Plane session = scene.couch_plane_in_camera();
  CouchMonitor monitor(scene.intrinsics);
  Frame frame;

  scene.seed = 11;  // new noise, same couch
  scene.render(frame);
  CouchCheck c = monitor.check(frame, session);
  INFO("still: tilt " << c.tilt_deg << " deg, shift " << c.shift_mm << " mm");
  CHECK(c.found);
  CHECK_FALSE(c.moved);

  scene.camera_height_mm += 15.0;  // the couch went down by 15 mm
  scene.render(frame);
  c = monitor.check(frame, session);
  INFO("lowered: shift " << c.shift_mm << " mm");
  CHECK(c.moved);
  CHECK(c.shift_mm == Approx(15.0).margin(2.0));
  scene.camera_height_mm -= 15.0;  // back in place: the re-check passes again (couch_moved released)
  scene.render(frame);
  c = monitor.check(frame, session);
  INFO("back: tilt " << c.tilt_deg << " deg, shift " << c.shift_mm << " mm");
  CHECK(c.found);
  CHECK_FALSE(c.moved);

  scene.tilt_deg = 2.5;  // the couch (relative to the camera) tilted
  scene.render(frame);
  c = monitor.check(frame, session);
  INFO("tilted: tilt " << c.tilt_deg << " deg");
  CHECK(c.moved);
  CHECK(c.tilt_deg == Approx(2.5).margin(0.5));

  std::fill(frame.depth.begin(), frame.depth.end(), std::uint16_t{0});  // camera blind
  c = monitor.check(frame, session);
  CHECK_FALSE(c.found);
  CHECK(c.moved);  // fail-safe
}
