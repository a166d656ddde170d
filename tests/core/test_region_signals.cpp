#include <catch2/catch.hpp>

#include "core/region_signals.hpp"
#include "synthetic_scene.hpp"

using namespace respgate;

namespace {
SessionGeometry geometry_of(const test::SyntheticScene& scene, double half_extent_mm) {
  SessionGeometry g;
  g.couch = scene.couch_plane_in_camera();
  g.frame = scene.couch_frame();
  g.region_count = 1;
  g.regions[0].set_name("box");
  g.regions[0].rho0_min_mm = g.regions[0].rho1_min_mm = -half_extent_mm;
  g.regions[0].rho0_max_mm = g.regions[0].rho1_max_mm = half_extent_mm;
  return g;
}

double measured_volume_ml(const test::SyntheticScene& scene, double half_extent_mm) {
  Frame frame;
  scene.render(frame);
  const RayTable rays(scene.intrinsics);
  PointCloud cloud;
  cloud.fill(frame, rays, 1);
  RegionSignalExtractor extractor;
  std::array<RegionSignal, kMaxRegions> out{};
  extractor.compute(cloud, geometry_of(scene, half_extent_mm), out);
  return out[0].volume_ml;
}
}  // namespace

TEST_CASE("a box of known size gives its volume within 1%") {
  struct Case {
    Eigen::Vector3d min, max;
    double tilt;
  };
  const Case cases[] = {
      {{-150, -100, 0}, {150, 100, 100}, 0.0},   // 6 l, centred
      {{-120, -60, 0}, {180, 140, 150}, 5.0},    // off-centre, taller, tilted camera
      {{-200, -150, 0}, {200, 150, 220}, 2.0},   // torso-sized
  };
  for (const Case& c : cases) {
    test::SyntheticScene scene;
    scene.has_box = true;
    scene.box = {c.min, c.max};
    scene.tilt_deg = c.tilt;
    const Eigen::Vector3d size = c.max - c.min;
    const double truth_ml = size.x() * size.y() * size.z() * 1e-3;
    const double measured = measured_volume_ml(scene, 380.0);
    INFO("box " << size.transpose() << " mm: truth " << truth_ml << " ml, measured " << measured << " ml");
    CHECK(std::abs(measured - truth_ml) < 0.01 * truth_ml);
  }
}

TEST_CASE("displacement: a region moving towards the camera reads positive") {
  test::SyntheticScene scene;
  scene.has_box = true;
  scene.box = {{-150, -100, 0}, {150, 100, 100}};
  SessionGeometry g = geometry_of(scene, 120.0);
  g.regions[0].rho0_min_mm = -90;  // only the box top
  g.regions[0].rho0_max_mm = 90;
  g.regions[0].rho1_min_mm = -60;
  g.regions[0].rho1_max_mm = 60;
  const RayTable rays(scene.intrinsics);
  RegionSignalExtractor extractor;
  std::array<RegionSignal, kMaxRegions> out{};
  PointCloud cloud;
  Frame frame;
  scene.render(frame);
  cloud.fill(frame, rays, 1);
  extractor.compute(cloud, g, out);
  CHECK(out[0].displacement_mm == Approx(0.0).margin(1e-3));
  scene.box.max_mm.z() += 7.0;  // inhale by 7 mm
  scene.render(frame);
  cloud.fill(frame, rays, 1);
  extractor.compute(cloud, g, out);
  CHECK(out[0].displacement_mm == Approx(7.0).margin(0.2));
  CHECK(out[0].valid_points > 500);
}
