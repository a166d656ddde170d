// The couch re-check: the detection behind it finds a couch that the patient and noise leave
// visible only in pieces, on the frames the daemon hands it (the pipeline's filtered frames)
// at 160x160 and 200x200; and the rule that turns re-check results into the couch_moved hold.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/pipeline/pipeline.hpp"
#include "core/scene/couch_monitor.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/synthetic_scene.hpp"

using namespace respgate;

namespace {

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

CouchCheck found_at(double shift_mm, double tilt_deg, bool moved) {
  CouchCheck c;
  c.found = true;
  c.shift_mm = shift_mm;
  c.tilt_deg = tilt_deg;
  c.moved = moved;
  return c;
}

CouchCheck not_found() { return CouchCheck{}; }

}  // namespace

TEST_CASE("a couch seen only as strips cut into pieces smaller than min_share is still found") {
  // The patient covers the middle of the couch; straps (tall enough to make depth edges) cut
  // each strip beside it into pieces of well under 3 % of the image each, together well over.
  test::SyntheticScene scene;
  scene.noise_mm = 6.0;
  scene.tilt_deg = 2.0;
  scene.extra_boxes.push_back({{-2000, -240, 0}, {2000, 240, 220}});  // the patient, end to end
  for (double x = -450.0; x <= 450.0; x += 150.0) scene.extra_boxes.push_back({{x - 15, -500, 0}, {x + 15, 500, 120}});
  Frame frame;
  scene.render(frame);
  const RayTable rays(scene.intrinsics);
  PointCloud cloud;
  cloud.fill(frame, rays, 1);
  CouchDetector detector;
  const auto found = detector.detect(cloud, frame);
  const Plane truth = scene.couch_plane_in_camera();
  REQUIRE(found);
  INFO("found " << found->fit.plane.offset << " mm (couch " << truth.offset << "), seed " << found->component_pixels
                << " px, " << found->support_pixels << " points on it, candidates:\n"
                << detector.describe_candidates());
  CHECK(static_cast<double>(found->component_pixels) < detector.params().min_share * 200.0 * 200.0);  // the case
  CHECK(angle_deg(found->fit.plane.normal, truth.normal) < 0.5);
  CHECK(std::abs(found->fit.plane.offset - truth.offset) < 1.5);
}

TEST_CASE("the re-check finds the phantom's couch in place on every filtered frame at 160x160 and 200x200") {
  // The frames the daemon hands the re-check; before, one in eight at 160x160 found no couch
  // (and one in thirty at 200x200 on raw frames, with a plane off by 7 mm and 1.7 degrees).
  for (const int size : {160, 200}) {
    PhantomConfig pc;
    pc.width = pc.height = size;
    pc.realtime_pacing = false;
    SimPhantom phantom(pc);
    Pipeline pipeline(phantom.intrinsics(), PipelineConfig{});
    CouchMonitor monitor(phantom.intrinsics());
    Frame frame;
    frame.resize(size, size);
    FrameResult result;
    int checks = 0, in_place = 0;
    double max_shift_mm = 0.0, max_tilt_deg = 0.0;
    for (int i = 0; i < 400; ++i) {
      REQUIRE(phantom.read(frame, std::chrono::milliseconds(100)) == ReadStatus::kFrame);
      pipeline.process(frame, true, 0, result);
      if (!pipeline.geometry() || frame.seq % 8 != 0) continue;
      const CouchCheck c = monitor.check(pipeline.filtered_frame(), pipeline.geometry()->couch);
      ++checks;
      in_place += c.found && !c.moved ? 1 : 0;
      if (c.found) max_shift_mm = std::max(max_shift_mm, std::abs(c.shift_mm));
      if (c.found) max_tilt_deg = std::max(max_tilt_deg, c.tilt_deg);
    }
    INFO(size << "x" << size << ": " << in_place << " of " << checks << " in place, max |shift| " << max_shift_mm
              << " mm, max tilt " << max_tilt_deg << " deg");
    CHECK(checks >= 45);
    CHECK(in_place == checks);
    CHECK(max_shift_mm < 2.0);  // well inside the 5 mm tolerance
    CHECK(max_tilt_deg < 0.3);  // well inside the 1 degree tolerance
  }
}

TEST_CASE("the re-check finds the phantom's couch moved on the first filtered frame after it went down 15 mm") {
  for (const int size : {160, 200}) {
    PhantomConfig pc;
    pc.width = pc.height = size;
    pc.realtime_pacing = false;
    pc.couch_shift_after_s = 3.0;
    pc.couch_shift_mm = 15.0;
    SimPhantom phantom(pc);
    Pipeline pipeline(phantom.intrinsics(), PipelineConfig{});
    CouchMonitor monitor(phantom.intrinsics());
    CouchRecheckRule rule;
    Frame frame;
    frame.resize(size, size);
    FrameResult result;
    bool held_before = false;
    std::optional<CouchCheck> after;
    for (int i = 0; i < 80 && !after; ++i) {
      REQUIRE(phantom.read(frame, std::chrono::milliseconds(100)) == ReadStatus::kFrame);
      pipeline.process(frame, true, 0, result);
      if (!pipeline.geometry() || frame.seq % 10 != 0) continue;
      const CouchCheck c = monitor.check(pipeline.filtered_frame(), pipeline.geometry()->couch);
      const bool hold = rule.update(c);
      if (static_cast<double>(frame.seq) / pc.frame_rate_hz < 3.0)
        held_before = held_before || hold;
      else
        after = c;
    }
    REQUIRE(after);
    INFO(size << "x" << size << ": shift " << after->shift_mm << " mm, tilt " << after->tilt_deg << " deg");
    CHECK_FALSE(held_before);
    CHECK(after->found);
    CHECK(after->moved);
    CHECK(after->shift_mm == Approx(15.0).margin(2.0));
    CHECK(rule.holding());
  }
}

TEST_CASE("one re-check that finds no couch does not hold the beam") {
  CouchRecheckRule rule(3);
  CHECK_FALSE(rule.update(found_at(0.2, 0.05, false)));
  CHECK_FALSE(rule.update(not_found()));
  CHECK(rule.consecutive_misses() == 1);
  CHECK_FALSE(rule.update(found_at(-0.3, 0.04, false)));
  CHECK(rule.consecutive_misses() == 0);
}

TEST_CASE("re-checks that find no couch hold once misses_to_hold come in a row, and a couch found in place releases") {
  CouchRecheckRule rule(3);
  CHECK_FALSE(rule.update(not_found()));
  CHECK_FALSE(rule.update(not_found()));
  CHECK(rule.update(not_found()));
  CHECK(rule.update(not_found()));  // stays held
  CHECK_FALSE(rule.update(found_at(0.1, 0.02, false)));
  // A couch found in place between misses starts the count again.
  CHECK_FALSE(rule.update(not_found()));
  CHECK_FALSE(rule.update(not_found()));
  CHECK_FALSE(rule.update(found_at(0.1, 0.02, false)));
  CHECK_FALSE(rule.update(not_found()));
  CHECK_FALSE(rule.update(not_found()));
  CHECK(rule.update(not_found()));
}

TEST_CASE("a couch found moved or tilted holds at once, and a miss after it does not release") {
  CouchRecheckRule rule(3);
  CHECK(rule.update(found_at(15.0, 0.1, true)));
  CHECK(rule.update(not_found()));
  CHECK(rule.update(found_at(0.3, 2.5, true)));
  CHECK_FALSE(rule.update(found_at(0.3, 0.1, false)));  // back in place
}

TEST_CASE("with misses_to_hold 1 every re-check that finds no couch holds") {
  CouchRecheckRule rule(1);
  CHECK(rule.update(not_found()));
  CHECK_FALSE(rule.update(found_at(0.0, 0.0, false)));
  CHECK(CouchRecheckRule(0).misses_to_hold() == 1);  // never less than one
}
