// The pipeline on the simulated phantom: geometry found, signals follow the truth, faults hold,
// and process() allocates nothing once the session geometry is established.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/statistics.hpp"
#include "tests/support/synthetic_scene.hpp"

using namespace respgate;

namespace {

struct Session {
  PhantomConfig pc;
  std::unique_ptr<SimPhantom> phantom;
  std::unique_ptr<Pipeline> pipeline;
  Frame frame;
  FrameResult result;

  explicit Session(PipelineConfig config = {}) {
    pc.realtime_pacing = false;
    pc.seed = 3;
    phantom = std::make_unique<SimPhantom>(pc);
    pipeline = std::make_unique<Pipeline>(phantom->intrinsics(), config);
    frame.resize(pc.width, pc.height);
  }
  void step(bool armed = true) {
    REQUIRE(phantom->read(frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    pipeline->process(frame, armed, 0, result);
  }
};

}  // namespace

TEST_CASE("pipeline: the phantom's couch, body axes and two regions are found") {
  Session s;
  s.step();
  s.step();
  const auto& g = s.pipeline->geometry();
  REQUIRE(g.has_value());
  REQUIRE(g->region_count == 2);
  CHECK(g->regions[0].name_str() == "thorax");
  CHECK(g->regions[1].name_str() == "abdomen");
  // The couch plane against the phantom's pose: world +Z in camera coordinates.
  const Eigen::Vector3d up = s.phantom->camera_to_world().linear().transpose() * Eigen::Vector3d::UnitZ();
  CHECK(std::acos(std::min(1.0, g->couch.normal.dot(up))) * 180.0 / M_PI < 0.5);
  CHECK(g->couch.offset == Approx(s.pc.camera_height_mm).margin(2.0));
  // rho0 runs towards the head: world +X.
  const Eigen::Vector3d head = s.phantom->camera_to_world().linear().transpose() * Eigen::Vector3d::UnitX();
  CHECK(g->frame.rotation.row(0).dot(head.transpose()) > 0.99);
  // The torso is 600 mm long and 360 mm wide; the visible part is what the regions cover.
  INFO("torso " << g->torso_length_mm << " x " << g->torso_width_mm << " mm");
  CHECK(g->torso_length_mm > 350.0);
  CHECK(g->torso_length_mm < 650.0);
  CHECK(g->torso_width_mm > 300.0);
  CHECK(g->torso_width_mm < 460.0);
}

TEST_CASE("pipeline: the displacement signals follow the phantom's truth") {
  Session s;
  std::vector<double> truth[2], measured[2];
  for (int k = 0; k < 20 * 30; ++k) {
    s.step();
    if (k < 2) continue;
    for (std::size_t r = 0; r < 2; ++r) {
      truth[r].push_back(s.frame.truth[r]);
      measured[r].push_back(s.result.regions[r].displacement_mm);
    }
  }
  const double r_thorax = test::pearson(truth[0], measured[0]), r_abdomen = test::pearson(truth[1], measured[1]);
  INFO("correlation thorax " << r_thorax << ", abdomen " << r_abdomen);
  CHECK(r_thorax > 0.99);    // 4 mm breath in 6 mm per-pixel noise
  CHECK(r_abdomen > 0.995);  // 8 mm breath
}

TEST_CASE("pipeline: garbage frames, lost frames and wrong sizes hold") {
  Session s;
  for (int k = 0; k < 5; ++k) s.step();
  CHECK((s.result.hold_reasons & (kHoldNoCouch | kHoldNoPatient | kHoldCameraFault | kHoldFrameGap)) == 0);

  s.phantom->inject_fault(SimPhantom::Fault::kGarbage);
  s.step();
  CHECK((s.result.hold_reasons & kHoldNoCouch) != 0);
  CHECK_FALSE(s.result.beam_enable);
  s.phantom->inject_fault(SimPhantom::Fault::kNone);
  s.step();
  CHECK((s.result.hold_reasons & kHoldNoCouch) == 0);

  // A lost frame: skip one.
  REQUIRE(s.phantom->read(s.frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
  s.step();
  CHECK((s.result.hold_reasons & kHoldFrameGap) != 0);
  s.step();
  CHECK((s.result.hold_reasons & kHoldFrameGap) == 0);

  Frame small;
  small.resize(10, 10);
  small.seq = s.frame.seq + 1;
  s.pipeline->process(small, true, 0, s.result);
  CHECK((s.result.hold_reasons & kHoldCameraFault) != 0);
  CHECK_FALSE(s.result.beam_enable);
  s.step();  // a good frame again: the camera fault is gone (the gap it left is reported)
  CHECK((s.result.hold_reasons & kHoldCameraFault) == 0);

  s.pipeline->process_missing_frame(s.frame.capture_ns + 100'000'000, true, 0, s.result);
  CHECK((s.result.hold_reasons & kHoldNoFreshFrame) != 0);
  CHECK_FALSE(s.result.beam_enable);
}

TEST_CASE("pipeline: process() allocates nothing once the session geometry is established") {
#ifdef RESPGATE_TEST_SANITIZED
  SUCCEED("allocation counting is off under sanitizers");
#else
  Session s;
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
#endif
}

TEST_CASE("pipeline: the head end is found from the body's shape, whichever way the camera is turned") {
  for (const bool turned : {false, true}) {
    PhantomConfig pc;
    pc.realtime_pacing = false;
    pc.p1 = pc.p2 = 0.0;  // radially symmetric optics: turning the image by 180 degrees is a camera rotation
    SimPhantom phantom(pc);
    PipelineConfig cfg;
    cfg.segmentation.head = HeadDirection::kAuto;
    cfg.segmentation.head_fallback = HeadDirection::kImageBottom;  // wrong for the unturned camera
    Pipeline pipeline(phantom.intrinsics(), cfg);
    Frame frame;
    frame.resize(pc.width, pc.height);
    FrameResult r;
    for (int k = 0; k < 3; ++k) {
      REQUIRE(phantom.read(frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
      if (turned) {  // the camera turned by 180 degrees about its axis: the head at the image bottom
        std::reverse(frame.depth.begin(), frame.depth.end());
        std::reverse(frame.amplitude.begin(), frame.amplitude.end());
      }
      pipeline.process(frame, true, 0, r);
    }
    const auto& g = pipeline.geometry();
    REQUIRE(g.has_value());
    CHECK(g->head_found_automatically);
    Eigen::Vector3d head = phantom.camera_to_world().linear().transpose() * Eigen::Vector3d::UnitX();
    if (turned) head = Eigen::Vector3d(-head.x(), -head.y(), head.z());
    INFO((turned ? "turned" : "upright") << ": rho0 . head = " << g->frame.rotation.row(0).dot(head.transpose()));
    CHECK(g->frame.rotation.row(0).dot(head.transpose()) > 0.99);
    CHECK(g->regions[0].name_str() == "thorax");
  }
}

TEST_CASE("pipeline: the automatic surrogate moves to the region that breathes most, only while the beam is held") {
  PhantomConfig pc;
  pc.realtime_pacing = false;
  pc.thorax_amplitude_mm = 12.0;  // chest breathing: the thorax has the energy
  pc.abdomen_amplitude_mm = 2.0;
  SimPhantom phantom(pc);
  PipelineConfig cfg;
  cfg.auto_surrogate = true;
  cfg.gate.region_index = 1;  // starts on the abdomen
  Pipeline pipeline(phantom.intrinsics(), cfg);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult r;
  int switches = 0, last_region = -2;
  bool last_enable = false, switched_under_beam = false;
  for (int k = 0; k < 20 * 45; ++k) {
    REQUIRE(phantom.read(frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    frame.capture_ns = static_cast<std::int64_t>(static_cast<double>(frame.seq) / pc.frame_rate_hz * 1e9);
    pipeline.process(frame, true, 0, r);
    if (last_region >= 0 && r.gating_region_index != last_region) {
      ++switches;
      switched_under_beam = switched_under_beam || last_enable;
    }
    last_region = r.gating_region_index;
    last_enable = r.beam_enable;
  }
  CHECK(r.gating_region_index == 0);  // thorax
  CHECK(switches == 1);
  CHECK_FALSE(switched_under_beam);
}

TEST_CASE("pipeline: an empty couch holds with no_patient; a patient lying down releases it") {
  test::SyntheticScene scene;  // the couch plane alone
  scene.noise_mm = 4.0;
  Pipeline pipeline(scene.intrinsics, PipelineConfig{});
  Frame frame;
  FrameResult r;
  for (std::uint64_t k = 1; k <= 3; ++k) {
    scene.seed = k;
    scene.render(frame);
    frame.seq = k;
    pipeline.process(frame, true, 0, r);
    CHECK((r.hold_reasons & kHoldNoPatient) != 0);
    CHECK((r.hold_reasons & kHoldNoCouch) == 0);  // the couch itself is seen
    CHECK_FALSE(r.beam_enable);
  }
  scene.has_box = true;  // someone lies down
  scene.box = {{-250, -170, 0}, {300, 170, 210}};
  // The temporal-variance filter distrusts pixels that just changed by 21 cm, for up to its
  // window (8 frames): the patient is found once the new scene is steady.
  std::uint64_t found_at = 0;
  for (std::uint64_t k = 4; k < 16 && !found_at; ++k) {
    scene.seed = k;
    scene.render(frame);
    frame.seq = k;
    pipeline.process(frame, true, 0, r);
    if ((r.hold_reasons & kHoldNoPatient) == 0) found_at = k;
  }
  INFO("patient found at frame " << found_at);
  CHECK(found_at != 0);
  CHECK(found_at <= 4 + 9);
  REQUIRE(pipeline.geometry().has_value());
}

TEST_CASE("pipeline: a calibration for another image size is named by both sizes, and the constructor refuses it") {
  PipelineConfig config;
  const CameraIntrinsics camera = CameraIntrinsics::with_fov(64, 48, 60.0);
  std::string error;
  CHECK(calibration_fits_camera(config, camera, error));  // none: nothing to fit
  config.calibration = std::make_shared<DistanceCalibration>(64, 48, 8, 2, 1);
  CHECK(calibration_fits_camera(config, camera, error));
  CHECK(error.empty());

  config.calibration = std::make_shared<DistanceCalibration>(100, 80, 10, 2, 1);
  CHECK_FALSE(calibration_fits_camera(config, camera, error));
  CHECK(error == "the distance calibration is for 100x80 pixels, the camera has 64x48");
  try {
    Pipeline pipeline(camera, config);
    FAIL("the constructor accepted a calibration of another size");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()) == "Pipeline: " + error);
  }
}
