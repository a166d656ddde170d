// Regions: layouts (halves, grid, custom), exact clipping of triangles at region
// borders, per-region quality figures, the breathing type, and the configuration of regions.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "core/signals/breathing_analysis.hpp"
#include "core/signals/region_signals.hpp"
#include "daemon/respgated/config.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/synthetic_scene.hpp"

using namespace respgate;

namespace {

RegionBox box_of(const char* name, double r0_min, double r0_max, double r1_min, double r1_max) {
  RegionBox b;
  b.set_name(name);
  b.rho0_min_mm = r0_min;
  b.rho0_max_mm = r0_max;
  b.rho1_min_mm = r1_min;
  b.rho1_max_mm = r1_max;
  return b;
}

// A rows x cols grid over [r0_min, r0_max] x [r1_min, r1_max].
SessionGeometry grid_geometry(const test::SyntheticScene& scene, int rows, int cols, double r0_min, double r0_max,
                              double r1_min, double r1_max) {
  SessionGeometry g;
  g.couch = scene.couch_plane_in_camera();
  g.frame = scene.couch_frame();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double a0 = r0_min + (r0_max - r0_min) * r / rows,
                   a1 = r + 1 == rows ? r0_max : r0_min + (r0_max - r0_min) * (r + 1) / rows;
      const double b0 = r1_min + (r1_max - r1_min) * c / cols,
                   b1 = c + 1 == cols ? r1_max : r1_min + (r1_max - r1_min) * (c + 1) / cols;
      g.regions[static_cast<std::size_t>(g.region_count++)] = box_of("cell", a0, a1, b0, b1);
    }
  return g;
}

// The signals once the extractor has learned the (static) scene: it publishes a volume only
// after its per-pixel model has learned for a while.
std::array<RegionSignal, kMaxRegions> signals_of(const test::SyntheticScene& scene, const SessionGeometry& g) {
  Frame frame;
  scene.render(frame);
  const RayTable rays(scene.intrinsics);
  PointCloud cloud;
  cloud.fill(frame, rays, 1);
  RegionSignalExtractor extractor;
  std::array<RegionSignal, kMaxRegions> out{};
  for (int k = 0; k < 60; ++k) extractor.compute(cloud, g, out);
  return out;
}

struct PhantomSession {
  PhantomConfig pc;
  std::unique_ptr<SimPhantom> phantom;
  std::unique_ptr<Pipeline> pipeline;
  Frame frame;
  FrameResult result;

  explicit PhantomSession(PipelineConfig config = {}, PhantomConfig phantom_config = {}) : pc(phantom_config) {
    pc.realtime_pacing = false;
    pc.seed = 3;
    phantom = std::make_unique<SimPhantom>(pc);
    pipeline = std::make_unique<Pipeline>(phantom->intrinsics(), config);
    frame.resize(pc.width, pc.height);
  }
  void step() {
    REQUIRE(phantom->read(frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    // Unpaced, the phantom stamps frames with the time they were rendered: use session time,
    // so that windows in seconds mean what they say.
    frame.capture_ns = static_cast<std::int64_t>(static_cast<double>(frame.seq) * 1e9 / pc.frame_rate_hz);
    pipeline->process(frame, true, 0, result);
  }
};

std::string first_error(const std::string& toml) {
  const ConfigResult r = parse_config(toml, "test.toml");
  return r.ok() ? std::string("accepted") : r.errors.front().key + ": " + r.errors.front().message;
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

TEST_CASE("regions: a clipped triangle's pieces add up to the triangle, exactly") {
  const Eigen::Vector3d a(-7.3, -2.1, 40.0), b(13.9, 4.4, 55.0), c(1.2, 17.8, 12.0);
  RegionBox all = box_of("all", -100, 100, -100, 100);
  const ClippedTriangle whole = clip_triangle_to_box(a, b, c, all);
  const double area = 0.5 * std::abs((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y()));
  CHECK(whole.area_mm2 == Approx(area).epsilon(1e-12));
  CHECK(whole.volume_ml == Approx(area * (a.z() + b.z() + c.z()) / 3.0 * 1e-3).epsilon(1e-12));
  // A 5 x 7 grid of cells through the triangle: the pieces add up.
  double area_sum = 0, volume_sum = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 7; ++j) {
      const RegionBox cell = box_of("cell", -10 + 5.0 * i, -5 + 5.0 * i, -5 + 3.5 * j, -1.5 + 3.5 * j);
      const ClippedTriangle p = clip_triangle_to_box(a, b, c, cell);
      area_sum += p.area_mm2;
      volume_sum += p.volume_ml;
    }
  CHECK(area_sum == Approx(area).epsilon(1e-10));
  CHECK(volume_sum == Approx(whole.volume_ml).epsilon(1e-10));
  // A half-plane cut through a flat triangle: the volume is the area times the height.
  const Eigen::Vector3d f0(0, 0, 10), f1(10, 0, 10), f2(0, 10, 10);
  const ClippedTriangle half = clip_triangle_to_box(f0, f1, f2, box_of("h", 0, 5, -1, 20));
  CHECK(half.area_mm2 == Approx(50.0 - 12.5));
  CHECK(half.volume_ml == Approx((50.0 - 12.5) * 10.0 * 1e-3));
}

TEST_CASE("regions: the volumes of a 3 x 4 grid add up to the union's within 0.1%") {
  struct Case {
    Eigen::Vector3d min, max;
    double tilt;
  };
  const Case cases[] = {
      {{-150, -100, 0}, {150, 100, 100}, 0.0},
      {{-200, -150, 0}, {200, 150, 220}, 2.0},
      {{-120, -60, 0}, {180, 140, 150}, 5.0},
  };
  for (const Case& c : cases) {
    test::SyntheticScene scene;
    scene.has_box = true;
    scene.box = {c.min, c.max};
    scene.tilt_deg = c.tilt;
    // The union [-260, 260] x [-190, 190] cuts through the couch around the box; the grid's
    // inner borders cut through the box (its top and its walls).
    const SessionGeometry grid = grid_geometry(scene, 3, 4, -260, 260, -190, 190);
    const SessionGeometry one = grid_geometry(scene, 1, 1, -260, 260, -190, 190);
    const auto g = signals_of(scene, grid);
    const auto u = signals_of(scene, one);
    double sum = 0;
    for (int r = 0; r < 12; ++r) sum += g[static_cast<std::size_t>(r)].volume_ml;
    const double truth = (c.max - c.min).prod() * 1e-3;
    INFO("grid sum " << sum << " ml, union " << u[0].volume_ml << " ml, box " << truth << " ml");
    CHECK(std::abs(sum - u[0].volume_ml) < 1e-3 * u[0].volume_ml);
    CHECK(std::abs(u[0].volume_ml - truth) < 0.02 * truth);  // the mesh's own error (edges, depth steps)
    // The couch around the box is partly hidden behind its top edges: coverage below 1 there.
    CHECK(u[0].coverage > 0.6f);
    CHECK(u[0].coverage < 0.99f);
    for (int r = 0; r < 12; ++r) {
      INFO("cell " << r << " coverage " << g[static_cast<std::size_t>(r)].coverage);
      CHECK(g[static_cast<std::size_t>(r)].coverage > 0.5f);
      CHECK(g[static_cast<std::size_t>(r)].coverage <= 1.0f);
    }
  }
}

TEST_CASE("regions: an unoccluded couch covers every cell of a grid") {
  test::SyntheticScene scene;
  scene.tilt_deg = 3.0;
  const SessionGeometry grid = grid_geometry(scene, 3, 4, -260, 260, -190, 190);
  const auto g = signals_of(scene, grid);
  for (int r = 0; r < 12; ++r) {
    CHECK(g[static_cast<std::size_t>(r)].coverage == Approx(1.0).margin(1e-3));
    CHECK(std::abs(g[static_cast<std::size_t>(r)].volume_ml) < 20.0);  // the couch: depth quantisation only
  }
}

TEST_CASE("regions: a clipped region's volume is the part of the box inside it") {
  test::SyntheticScene scene;
  scene.has_box = true;
  scene.box = {{-150, -100, 0}, {150, 100, 100}};
  // A region covering the box's x in [-37, 61], all of y: 98 x 200 x 100 mm = 1960 ml. Its
  // borders cut the box top between pixel columns.
  SessionGeometry g = grid_geometry(scene, 1, 1, -37, 61, -190, 190);
  const auto s = signals_of(scene, g);
  INFO("volume " << s[0].volume_ml);
  CHECK(s[0].volume_ml == Approx(1960.0).epsilon(0.01));
  CHECK(s[0].valid_points > 1000);
  CHECK(s[0].fit_residual_mm >= 0.0f);
}

TEST_CASE("regions: coverage falls where the region sees no surface") {
  test::SyntheticScene scene;
  scene.intrinsics = CameraIntrinsics::with_fov(200, 200, 40.0);
  // A region half outside the camera's view of the couch (the view is ~870 mm wide at 1.2 m).
  SessionGeometry g = grid_geometry(scene, 1, 1, 0, 1000, -100, 100);
  const auto s = signals_of(scene, g);
  INFO("coverage " << s[0].coverage);
  CHECK(s[0].coverage > 0.3f);
  CHECK(s[0].coverage < 0.6f);
}

TEST_CASE("regions: a grid layout on the phantom gives rows x cols regions in body order") {
  PipelineConfig halves_config;
  PipelineConfig grid_config;
  grid_config.segmentation.layout.kind = RegionLayoutKind::kGrid;
  grid_config.segmentation.layout.grid_rows = 3;
  grid_config.segmentation.layout.grid_cols = 4;
  grid_config.gate_region_name = "r2c1";
  PhantomSession halves(halves_config), grid(grid_config);
  for (int k = 0; k < 60; ++k) {  // the volume is published once the per-pixel model has learned
    halves.step();
    grid.step();
  }
  const auto& g = grid.pipeline->geometry();
  REQUIRE(g.has_value());
  REQUIRE(g->region_count == 12);
  CHECK(grid.result.region_count == 12);
  const std::vector<std::string> expected = layout_region_names(grid_config.segmentation.layout);
  CHECK(grid.pipeline->region_names() == expected);
  CHECK(expected.front() == "r0c0");
  CHECK(expected.back() == "r2c3");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      const RegionBox& b = g->regions[static_cast<std::size_t>(4 * r + c)];
      // Appended, not "r" + std::to_string(r) + ...: GCC 12 at -O3 warns falsely (-Wrestrict) on that.
      CHECK(b.name_str() == std::string("r").append(std::to_string(r)).append("c").append(std::to_string(c)));
      if (c > 0) CHECK(b.rho1_min_mm == g->regions[static_cast<std::size_t>(4 * r + c - 1)].rho1_max_mm);  // across
      if (r > 0)
        CHECK(b.rho0_max_mm == g->regions[static_cast<std::size_t>(4 * (r - 1) + c)].rho0_min_mm);  // towards the feet
    }
  CHECK(g->regions[0].abdominal_share == 0.0);
  CHECK(g->regions[4].abdominal_share == Approx(0.5));  // the middle row straddles the midline
  CHECK(g->regions[8].abdominal_share == 1.0);
  // Same frames, same torso: the grid's volumes add up to the halves' within 0.1%.
  double grid_sum = 0, halves_sum = 0;
  for (int r = 0; r < 12; ++r) grid_sum += grid.result.regions[static_cast<std::size_t>(r)].volume_ml;
  for (int r = 0; r < 2; ++r) halves_sum += halves.result.regions[static_cast<std::size_t>(r)].volume_ml;
  INFO("grid " << grid_sum << " ml, halves " << halves_sum << " ml");
  CHECK(std::abs(grid_sum - halves_sum) < 1e-3 * halves_sum);
  // The head-end row lies towards the head (the phantom's +X).
  const Eigen::Vector3d head = grid.phantom->camera_to_world().linear().transpose() * Eigen::Vector3d::UnitX();
  CHECK(g->frame.rotation.row(0).dot(head.transpose()) > 0.99);
  CHECK(g->regions[0].rho0_min_mm > g->regions[8].rho0_max_mm);
}

TEST_CASE("regions: a gate region the layout lacks holds with no_patient") {
  PipelineConfig config;
  config.gate_region_name = "pelvis";
  PhantomSession s(config);
  for (int k = 0; k < 3; ++k) s.step();
  CHECK_FALSE(s.pipeline->geometry().has_value());
  CHECK((s.result.hold_reasons & kHoldNoPatient) != 0);
  CHECK_FALSE(s.result.beam_enable);
}

TEST_CASE("regions: custom regions from the configuration") {
  const ConfigResult r = parse_config(R"(
[regions]
layout = "custom"
[[regions.custom]]
name = "sternum"
along_min = 0.0
along_max = 0.4
across_min = 0.3
across_max = 0.7
[[regions.custom]]
name = "belly"
unit = "mm"
along_min = 350
along_max = 550
across_min = -100
across_max = 100
[gate]
region = "belly"
)",
                                      "custom.toml");
  INFO(r.describe_errors("custom.toml"));
  REQUIRE(r.ok());
  const RegionLayout& layout = r.config.pipeline.segmentation.layout;
  REQUIRE(layout.kind == RegionLayoutKind::kCustom);
  REQUIRE(layout.custom.size() == 2);
  CHECK(layout.custom[1].unit == RegionUnit::kMillimetres);
  CHECK(r.config.pipeline.gate.region_index == 1);
  CHECK(r.config.pipeline.gate_region_name == "belly");
  CHECK(layout_region_names(layout) == std::vector<std::string>{"sternum", "belly"});

  PhantomSession s(r.config.pipeline);
  for (int k = 0; k < 10; ++k) s.step();  // the displacement is known after a few frames
  const auto& g = s.pipeline->geometry();
  REQUIRE(g.has_value());
  REQUIRE(g->region_count == 2);
  const RegionBox& sternum = g->regions[0];
  const RegionBox& belly = g->regions[1];
  CHECK(sternum.name_str() == "sternum");
  CHECK(belly.name_str() == "belly");
  CHECK(sternum.rho0_max_mm == Approx(g->torso_rho0_max_mm));
  CHECK(sternum.rho0_max_mm - sternum.rho0_min_mm == Approx(0.4 * g->torso_length_mm));
  CHECK(sternum.rho1_max_mm - sternum.rho1_min_mm == Approx(0.4 * g->torso_width_mm));
  CHECK(belly.rho0_max_mm == Approx(g->torso_rho0_max_mm - 350.0));
  CHECK(belly.rho0_max_mm - belly.rho0_min_mm == Approx(200.0));
  CHECK(0.5 * (belly.rho1_min_mm + belly.rho1_max_mm) == Approx(0.5 * (g->torso_rho1_min_mm + g->torso_rho1_max_mm)));
  CHECK(sternum.abdominal_share == 0.0);
  CHECK(s.result.regions[1].valid_points > 500);
  CHECK(s.result.regions[1].coverage > 0.9f);
}

TEST_CASE("regions: configuration errors in region definitions name the key") {
  const std::string custom = "[regions]\nlayout = \"custom\"\n[gate]\nregion = \"a\"\n";
  const std::string a =
      "[[regions.custom]]\nname = \"a\"\nalong_min = 0.0\nalong_max = 0.5\nacross_min = 0.0\nacross_max = 1.0\n";
  CHECK(starts_with(
      first_error(
          custom +
          "[[regions.custom]]\nname = \"a\"\nalong_min = 0.5\nalong_max = 0.2\nacross_min = 0\nacross_max = 1\n"),
      "regions.custom[0].along_max: must be greater than along_min (0.5), got 0.2"));
  CHECK(starts_with(first_error(custom + a + "widht = 3\n"), "regions.custom[0].widht: unknown key"));
  CHECK(starts_with(
      first_error(
          custom + a +
          "[[regions.custom]]\nname = \"a\"\nalong_min = 0.5\nalong_max = 1.0\nacross_min = 0\nacross_max = 1\n"),
      "regions.custom[1].name: \"a\" is already the name of another region"));
  CHECK(
      first_error(
          custom +
          "[[regions.custom]]\nname = \"a\"\nalong_min = 0.0\nalong_max = 0.5\nacross_min = 0.0\nacross_max = 1.5\n") ==
      "regions.custom[0].across_max: value 1.5 is outside [0, 1] (unit = \"fraction\")");
  CHECK(starts_with(
      first_error(custom + "[[regions.custom]]\nname = \"a\"\nalong_min = 0.0\nalong_max = 0.5\nacross_min = 0.0\n"),
      "regions.custom[0].across_max: missing"));
  CHECK(starts_with(
      first_error(custom +
                  "[[regions.custom]]\nalong_min = 0.0\nalong_max = 0.5\nacross_min = 0.0\nacross_max = 1.0\n"),
      "regions.custom[0].name: missing"));
  CHECK(starts_with(
      first_error(
          custom +
          "[[regions.custom]]\nname = \"a b\"\nalong_min = 0.0\nalong_max = 0.5\nacross_min = 0.0\nacross_max = 1.0\n"),
      "regions.custom[0].name: \"a b\" may contain only"));
  CHECK(starts_with(first_error(custom + "[[regions.custom]]\nname = \"a\"\nunit = \"inch\"\nalong_min = 0\nalong_max "
                                         "= 0.5\nacross_min = 0\nacross_max = 1\n"),
                    "regions.custom[0].unit: expected \"fraction\" or \"mm\""));
  CHECK(starts_with(first_error(custom + "[regions.custom]\nname = \"a\"\n"),
                    "regions.custom: expected an array of tables"));
  CHECK(starts_with(first_error(custom), "regions.custom: regions.layout = \"custom\" needs at least one"));
  CHECK(starts_with(first_error(a), "regions.custom: custom regions are given, but regions.layout is not \"custom\""));
  CHECK(first_error("[regions]\nlayout = \"grid\"\ngrid_rows = 5\ngrid_cols = 4\n[gate]\nregion = \"r0c0\"\n") ==
        "regions.grid_cols: a grid of 5 x 4 has more than 16 regions");
  CHECK(starts_with(first_error("[regions]\nlayout = \"grid\"\ngrid_rows = 3\ngrid_cols = 2\n"),
                    "gate.region: \"abdomen\" is not one of \"r0c0\", \"r0c1\", \"r1c0\""));
  CHECK(starts_with(first_error("[regions]\nlayout = \"rings\"\n"), "regions.layout: \"rings\" is not one of"));
  CHECK(starts_with(first_error("[analysis]\nlambda = 1.5\n"), "analysis.lambda: value 1.5 is outside [0, 1]"));
  CHECK(starts_with(first_error("[analysis]\nenergy_window_s = 1\n"), "analysis.energy_window_s: value 1 is outside"));
  // And the good ones.
  CHECK(first_error("[regions]\nlayout = \"grid\"\ngrid_rows = 4\ngrid_cols = 4\n[gate]\nregion = \"r3c1\"\n") ==
        "accepted");
  CHECK(first_error(custom + a) == "accepted");
  CHECK(first_error("[analysis]\nenergy_window_s = 30\nlambda = 0.6\n") == "accepted");
  const ConfigResult d = parse_config("", "empty");
  CHECK(d.config.pipeline.gate_region_name == "abdomen");
  CHECK(d.config.pipeline.analysis.energy_window_s == BreathingAnalysisParams{}.energy_window_s);
  CHECK(d.config.pipeline.analysis.lambda == 0.7);
}

TEST_CASE("breathing analysis: unknown before the window, then energy and alpha") {
  BreathingAnalysisParams p;
  p.energy_window_s = 10.0;
  p.max_frame_rate_hz = 25.0;
  BreathingAnalyzer analyzer(p);
  SessionGeometry g;
  g.region_count = 2;
  g.regions[0] = box_of("thorax", 0, 1, 0, 1);
  g.regions[1] = box_of("abdomen", -1, 0, 0, 1);
  g.regions[1].abdominal_share = 1.0;
  analyzer.configure(g);
  std::array<RegionSignal, kMaxRegions> s{};
  const double rate_hz = 20.0;
  for (int k = 0; k < 400; ++k) {
    const double t = k / rate_hz;
    // Thorax 1 mm amplitude, abdomen 3 mm, offsets that the mean correction removes.
    s[0].displacement_mm = static_cast<float>(5.0 + 1.0 * std::sin(2 * M_PI * 0.25 * t));
    s[1].displacement_mm = static_cast<float>(-2.0 + 3.0 * std::sin(2 * M_PI * 0.25 * t + 0.3));
    const BreathingAnalysisResult& r = analyzer.update(static_cast<std::int64_t>(t * 1e9), s);
    if (t < 9.9) {
      CHECK(r.type == BreathingType::kUnknown);
      CHECK(std::isnan(r.alpha));
    }
  }
  const BreathingAnalysisResult& r = analyzer.result();
  CHECK(r.type == BreathingType::kAbdominal);
  // 10 s of 0.25 Hz = 2.5 cycles: F ~ n a^2 / 2, alpha ~ 9 / 10.
  CHECK(r.alpha == Approx(0.9).margin(0.02));
  CHECK(r.energy_mm2[0] == Approx(201 * 0.5).epsilon(0.1));
  CHECK(std::string(breathing_type_name(r.type)) == "abdominal");
  // A region without a valid displacement for most of the window: unknown again.
  for (int k = 400; k < 700; ++k) {
    s[0].displacement_mm = std::numeric_limits<float>::quiet_NaN();
    analyzer.update(static_cast<std::int64_t>(k / rate_hz * 1e9), s);
  }
  CHECK(analyzer.result().type == BreathingType::kUnknown);
}

TEST_CASE("breathing analysis: a window without breathing above the noise keeps the last type") {
  BreathingAnalysisParams p;  // T = 5 s
  p.max_frame_rate_hz = 25.0;
  BreathingAnalyzer analyzer(p);
  SessionGeometry g;
  g.region_count = 2;
  g.regions[0] = box_of("thorax", 0, 1, 0, 1);
  g.regions[1] = box_of("abdomen", -1, 0, 0, 1);
  g.regions[1].abdominal_share = 1.0;
  analyzer.configure(g);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::array<RegionSignal, kMaxRegions> s{};
  int k = 0;
  const auto run = [&](double seconds, double thorax_mm, double abdomen_mm) {
    for (const int end = k + static_cast<int>(seconds * 20.0); k < end; ++k) {
      const double t = k / 20.0, b = std::sin(2 * M_PI * 0.25 * t);
      s[0].displacement_mm = static_cast<float>(thorax_mm * b + noise(rng));
      s[1].displacement_mm = static_cast<float>(abdomen_mm * b + noise(rng));
      analyzer.update(static_cast<std::int64_t>(t * 1e9), s);
    }
    return analyzer.result();
  };
  // Noise alone (a rigid object): alpha is computed, the type stays unknown.
  BreathingAnalysisResult r = run(8.0, 0.0, 0.0);
  CHECK(std::isfinite(r.alpha));
  CHECK(r.type == BreathingType::kUnknown);
  // Abdominal breathing, then a breath hold: the type stays abdominal.
  CHECK(run(8.0, 0.5, 2.0).type == BreathingType::kAbdominal);
  CHECK(run(8.0, 0.0, 0.0).type == BreathingType::kAbdominal);
  // Chest breathing again: within the window (5 s) the type follows.
  CHECK(run(5.0, 2.0, 0.5).type == BreathingType::kChest);
}

TEST_CASE("breathing type: chest- and abdomen-dominant phantoms are classified after the window") {
  struct Case {
    double thorax_mm, abdomen_mm;
    BreathingType expected;
  };
  const Case cases[] = {{10.0, 2.0, BreathingType::kChest}, {2.0, 10.0, BreathingType::kAbdominal}};
  for (const Case& c : cases) {
    PhantomConfig pc;
    pc.thorax_amplitude_mm = c.thorax_mm;
    pc.abdomen_amplitude_mm = c.abdomen_mm;
    PipelineConfig config;
    config.analysis.energy_window_s = 10.0;
    PhantomSession s(config, pc);
    const int frames = static_cast<int>(10.0 * pc.frame_rate_hz);  // the window, less the first frame
    for (int k = 0; k < frames; ++k) {
      s.step();
      CHECK(s.result.breathing.type == BreathingType::kUnknown);
    }
    for (int k = 0; k < 20; ++k) s.step();
    INFO("thorax " << c.thorax_mm << " mm, abdomen " << c.abdomen_mm << " mm: alpha " << s.result.breathing.alpha);
    CHECK(s.result.breathing.type == c.expected);
    CHECK(s.result.breathing.energy_mm2[0] > 0.0f);
    CHECK(s.result.breathing.energy_mm2[1] > 0.0f);
    if (c.expected == BreathingType::kChest) CHECK(s.result.breathing.alpha < 0.3f);
    if (c.expected == BreathingType::kAbdominal) CHECK(s.result.breathing.alpha > 0.8f);
    // A missing frame keeps the last analysis.
    FrameResult missing;
    s.pipeline->process_missing_frame(s.frame.capture_ns + 100'000'000, true, 0, missing);
    CHECK(missing.breathing.type == c.expected);
  }
}

TEST_CASE("regions: process() allocates nothing with a 4 x 4 grid and the analysis") {
#ifdef RESPGATE_TEST_SANITIZED
  SUCCEED("allocation counting is off under sanitizers");
#else
  PipelineConfig config;
  config.segmentation.layout.kind = RegionLayoutKind::kGrid;
  config.segmentation.layout.grid_rows = 4;
  config.segmentation.layout.grid_cols = 4;
  config.gate_region_name = "r2c1";
  PhantomSession s(config);
  for (int k = 0; k < 3; ++k) s.step();
  REQUIRE(s.pipeline->geometry().has_value());
  std::vector<Frame> frames(40);
  for (auto& f : frames) {
    f.resize(s.pc.width, s.pc.height);
    REQUIRE(s.phantom->read(f, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
  }
  t_allocations = 0;
  t_count_allocations = true;
  for (const auto& f : frames) s.pipeline->process(f, true, 0, s.result);
  s.pipeline->process_missing_frame(frames.back().capture_ns + 100'000'000, true, 0, s.result);
  t_count_allocations = false;
  CHECK(t_allocations == 0);
  CHECK(s.result.region_count == 16);
#endif
}

TEST_CASE("regions: the whole torso is found at every camera size from 120x100 on") {
  // Below about 160x120 pixels the profile's 10 mm bins held one pixel row or two in turn, the
  // torso split at a bin of one row and both halves lay in the chest: the bins widen there.
  const double torso_mm = PhantomScene::torso_top_x_mm - PhantomScene::torso_bottom_x_mm;
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{
           {120, 100}, {128, 96}, {140, 110}, {150, 120}, {160, 120}, {176, 144}, {200, 200}, {320, 240}}) {
    PhantomConfig pc;
    pc.realtime_pacing = false;
    pc.width = w;
    pc.height = h;
    SimPhantom phantom(pc);
    Pipeline pipeline(phantom.intrinsics(), PipelineConfig{});
    Frame frame;
    frame.resize(w, h);
    FrameResult r;
    for (int k = 0; k < 5 && !pipeline.geometry(); ++k) {
      REQUIRE(phantom.read(frame, std::chrono::milliseconds(100)) == ReadStatus::kFrame);
      pipeline.process(frame, true, 0, r);
    }
    INFO(w << "x" << h);
    REQUIRE(pipeline.geometry().has_value());
    CHECK(pipeline.geometry()->torso_length_mm == Approx(torso_mm).margin(30.0));
  }
}
