#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "core/signals/region_signals.hpp"
#include "tests/support/synthetic_scene.hpp"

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

// Frames the extractor needs before it publishes a volume (its per-pixel model learns first).
constexpr int kWarmupFrames = 60;

double measured_volume_ml(const test::SyntheticScene& scene, double half_extent_mm) {
  Frame frame;
  scene.render(frame);
  const RayTable rays(scene.intrinsics);
  PointCloud cloud;
  cloud.fill(frame, rays, 1);
  RegionSignalExtractor extractor;
  std::array<RegionSignal, kMaxRegions> out{};
  const SessionGeometry g = geometry_of(scene, half_extent_mm);
  for (int k = 0; k < kWarmupFrames; ++k) extractor.compute(cloud, g, out);
  return out[0].volume_ml;
}
}  // namespace

TEST_CASE("a box of known size gives its volume within 1%") {
  struct Case {
    Eigen::Vector3d min, max;
    double tilt;
  };
  const Case cases[] = {
      {{-150, -100, 0}, {150, 100, 100}, 0.0},  // 6 l, centred
      {{-120, -60, 0}, {180, 140, 150}, 5.0},   // off-centre, taller, tilted camera
      {{-200, -150, 0}, {200, 150, 220}, 2.0},  // torso-sized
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
  CHECK(out[0].displacement_mm == Approx(0.0).margin(1e-3));  // the reference frame
  // While no point knows its noise yet (a few frames) the mean is unweighted; then weighted.
  for (int k = 0; k < 8; ++k) {
    extractor.compute(cloud, g, out);
    CHECK(out[0].displacement_mm == Approx(0.0).margin(1e-3));
  }
  scene.box.max_mm.z() += 7.0;  // inhale by 7 mm
  scene.render(frame);
  cloud.fill(frame, rays, 1);
  extractor.compute(cloud, g, out);
  CHECK(out[0].displacement_mm == Approx(7.0).margin(0.2));
  CHECK(out[0].valid_points > 500);
  // The distance to the camera follows: 7 mm less along the couch normal.
  const float d7 = out[0].distance_mm;
  scene.box.max_mm.z() -= 7.0;
  scene.render(frame);
  cloud.fill(frame, rays, 1);
  extractor.compute(cloud, g, out);
  CHECK(out[0].displacement_mm == Approx(0.0).margin(0.2));
  CHECK(out[0].distance_mm - d7 == Approx(7.0).margin(0.3));
}

namespace {

// A noisy box, its top in a region, rendered frame after frame; the top at base + rise(k).
struct NoisyBox {
  test::SyntheticScene scene;
  SessionGeometry g;
  RayTable rays{scene.intrinsics};
  RegionSignalExtractor extractor;
  std::array<RegionSignal, kMaxRegions> out{};
  PointCloud cloud;
  Frame frame;
  std::mt19937_64 rng{7};

  explicit NoisyBox(double noise_mm, SignalParams params = {}) : extractor(params) {
    scene.has_box = true;
    scene.box = {{-150, -100, 0}, {150, 100, 100}};
    scene.noise_mm = noise_mm;
    scene.tilt_deg = 2.0;
    g = geometry_of(scene, 120.0);
    g.regions[0].rho0_min_mm = -120;  // the box top
    g.regions[0].rho0_max_mm = 120;
    g.regions[0].rho1_min_mm = -80;
    g.regions[0].rho1_max_mm = 80;
  }
  // Renders the box with its top at 100 + rise_mm and computes the signals; then applies
  // edit to the frame first if given (dropouts, flying pixels).
  // As SyntheticScene::render, without building a ray table per frame.
  void render() {
    frame.resize(scene.intrinsics.width, scene.intrinsics.height);
    frame.depth_unit_mm = 0.25f;
    const Eigen::Matrix3d r = scene.camera_to_world();
    std::normal_distribution<double> noise(0.0, scene.noise_mm > 0 ? scene.noise_mm : 1.0);
    for (std::size_t i = 0; i < frame.depth.size(); ++i) {
      const double t = scene.trace(r * rays.ray(i).cast<double>());
      if (t <= 0) {
        frame.depth[i] = frame.amplitude[i] = 0;
        continue;
      }
      const double d = t + (scene.noise_mm > 0 ? noise(rng) : 0.0);
      frame.depth[i] = static_cast<std::uint16_t>(std::lround(d / frame.depth_unit_mm));
      frame.amplitude[i] = 3000;
    }
  }
  template <typename Edit>
  const RegionSignal& step(double rise_mm, Edit edit) {
    scene.box.max_mm.z() = 100.0 + rise_mm;
    render();
    edit(frame);
    cloud.fill(frame, rays, 1);
    extractor.compute(cloud, g, out);
    return out[0];
  }
  const RegionSignal& step(double rise_mm) {
    return step(rise_mm, [](Frame&) {});
  }
};

double mean_of(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0;
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

}  // namespace

TEST_CASE("distance signal: far below the per-pixel noise on a rigid object, and no drift") {
  // 6 mm per-pixel noise; the box top has about 2700 pixels: a mean of them alone has
  // 6 / sqrt(2700) = 0.12 mm of noise. The first 60 frames are the per-pixel model's learning.
  NoisyBox box(6.0);
  std::vector<double> d;
  for (int k = 0; k < 300; ++k) {
    const RegionSignal& s = box.step(0.0);
    REQUIRE(std::isfinite(s.displacement_mm));
    if (k >= 60) d.push_back(s.displacement_mm);
  }
  const double m = mean_of(d, 0, d.size());
  double ss = 0;
  for (double x : d) ss += (x - m) * (x - m);
  const double rms = std::sqrt(ss / static_cast<double>(d.size()));
  // The level wanders by about 0.02 mm over minutes (measured over 400 s), it does not drift.
  const double drift = mean_of(d, d.size() - 100, d.size()) - mean_of(d, 0, 100);
  INFO("rms " << rms << " mm, drift " << drift << " mm over " << d.size() << " frames");
  CHECK(rms < 0.08);
  CHECK(std::abs(drift) < 0.04);
  // The zero is the first frame's surface, as well as the first frames tell it (their
  // estimate has the noise of a mean without weights, 6 mm / sqrt(2700) ~ 0.1 mm or more).
  CHECK(std::abs(m) < 0.4);
  CHECK(box.out[0].valid_points > 2000);
}

TEST_CASE(
    "distance signal: a slow motion keeps its amplitude and level (the per-pixel learning does not high-pass it)") {
  NoisyBox box(3.0);
  std::vector<double> truth, measured;
  const double period_frames = 200.0;  // 10 s at 20 Hz
  for (int k = 0; k < 800; ++k) {
    const double rise = 5.0 + 5.0 * std::sin(2.0 * M_PI * k / period_frames);
    const RegionSignal& s = box.step(rise);
    if (k >= 10) {
      truth.push_back(rise);
      measured.push_back(s.displacement_mm);
    }
  }
  // measured = gain * truth + offset (the reference is the first frame's rise, 5 mm).
  const double mt = mean_of(truth, 0, truth.size()), mm = mean_of(measured, 0, measured.size());
  double stm = 0, stt = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    stm += (truth[i] - mt) * (measured[i] - mm);
    stt += (truth[i] - mt) * (truth[i] - mt);
  }
  const double gain = stm / stt, offset = mm - gain * mt;
  INFO("gain " << gain << ", offset " << offset << " mm");
  CHECK(gain == Approx(1.0).margin(0.02));
  CHECK(offset == Approx(-5.0).margin(0.4));  // the zero: see the rigid object's test
  // The same over the last cycle alone: nothing was learned away.
  double last_max = -1e9, last_min = 1e9;
  for (std::size_t i = measured.size() - 200; i < measured.size(); ++i) {
    last_max = std::max(last_max, measured[i]);
    last_min = std::min(last_min, measured[i]);
  }
  CHECK(last_max - last_min == Approx(10.0).margin(0.4));
}

TEST_CASE("distance signal: a sudden rise (cough) passes the smoothing at once") {
  NoisyBox box(6.0);
  for (int k = 0; k < 100; ++k) box.step(0.0);
  const RegionSignal& s = box.step(10.0);
  INFO("displacement " << s.displacement_mm);
  CHECK(s.displacement_mm > 9.5f);
}

TEST_CASE("region signals: dropouts and flying pixels take neither volume nor displacement away") {
  NoisyBox clean(0.0), holey(0.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto damage = [&](Frame& f) {
    for (std::size_t i = 0; i < f.depth.size(); ++i) {
      if (f.depth[i] == 0) continue;
      const double x = u01(rng);
      if (x < 0.01)
        f.depth[i] = 0;  // dropout
      else if (x < 0.015)
        f.depth[i] = static_cast<std::uint16_t>(f.depth[i] + 1200);  // 300 mm too far
    }
  };
  for (int k = 0; k < 70; ++k) {
    clean.step(0.0);
    holey.step(0.0, damage);
  }
  const double rise = 6.0;
  const RegionSignal& c = clean.step(rise);
  const RegionSignal& h = holey.step(rise, damage);
  INFO("volume clean " << c.volume_ml << " ml, damaged " << h.volume_ml << " ml; displacement " << c.displacement_mm
                       << " / " << h.displacement_mm << " mm");
  REQUIRE(std::isfinite(c.volume_ml));
  CHECK(std::abs(h.volume_ml - c.volume_ml) < 0.005 * c.volume_ml);
  CHECK(h.displacement_mm == Approx(c.displacement_mm).margin(0.05));
  CHECK(c.displacement_mm == Approx(rise).margin(0.05));
}

TEST_CASE("region signals: a new couch frame without a new reference keeps the same points in the region") {
  // The couch frame turned by 180 degrees about its normal (rho0 and rho1 negated, exact in
  // float) and the region symmetric about the origin: the same pixels, the same reference
  // points, so the same signals as without the turn.
  NoisyBox fixed(3.0), turned(3.0);
  for (int k = 0; k < 120; ++k) {
    if (k == 60) {
      turned.g.frame.rotation.row(0) *= -1.0;
      turned.g.frame.rotation.row(1) *= -1.0;
    }
    const double rise = 4.0 * std::sin(2.0 * M_PI * k / 40.0);
    const RegionSignal a = fixed.step(rise);
    const RegionSignal b = turned.step(rise);
    INFO("frame " << k);
    REQUIRE(b.valid_points == a.valid_points);
    REQUIRE(b.displacement_mm == Approx(a.displacement_mm).margin(1e-4));
  }
}
