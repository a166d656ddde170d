// Events in the simulated session, through the whole pipeline and gate: a cough holds the
// beam within a frame or two of its onset, and breathing resumes gating after regular cycles.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"

using namespace respgate;

TEST_CASE("a cough in the simulated phantom holds the beam within one frame of its first visible frame") {
  PhantomConfig pc;
  pc.realtime_pacing = false;
  pc.seed = 21;
  pc.abdomen_amplitude_mm = 10.0;
  pc.cough_at_s = 40.0;
  SimPhantom phantom(pc);
  PipelineConfig cfg;
  cfg.gate.window_lower = -1.0;
  cfg.gate.window_upper = 50.0;  // wide: only the filter's holds matter here
  Pipeline pipeline(phantom.intrinsics(), cfg);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult r;
  std::uint64_t onset_seq = 0, hold_seq = 0, released_seq = 0;
  bool on_before = false, on_during = false;
  for (int k = 0; k < 20 * 70; ++k) {
    REQUIRE(phantom.read(frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    frame.capture_ns = static_cast<std::int64_t>(static_cast<double>(frame.seq) / pc.frame_rate_hz * 1e9);
    pipeline.process(frame, true, 0, r);
    const double t_s = static_cast<double>(frame.seq) / pc.frame_rate_hz;
    if (t_s > 30.0 && t_s < pc.cough_at_s) on_before = on_before || r.beam_enable;
    if (t_s > pc.cough_at_s && !onset_seq) onset_seq = frame.seq;  // the first frame the cough shows in
    if (onset_seq && !hold_seq && (r.hold_reasons & kHoldIrregular)) hold_seq = frame.seq;
    if (hold_seq && t_s <= pc.cough_at_s + 0.5) on_during = on_during || r.beam_enable;
    if (hold_seq && !released_seq && r.beam_enable) released_seq = frame.seq;
  }
  REQUIRE(on_before);  // the beam was on before the cough
  REQUIRE(hold_seq != 0);
  const std::uint64_t frames = hold_seq - onset_seq;
  INFO("cough onset frame " << onset_seq << ", HOLD (irregular) at frame " << hold_seq << ", beam again at frame "
                            << released_seq);
  CHECK(frames <= 1);
  CHECK_FALSE(on_during);
  CHECK(released_seq > hold_seq + 3 * 20 * 3);  // three regular cycles (4 s each) at least... minus the one in progress
  std::printf("cough: HOLD %llu frame(s) after onset (%.0f ms), beam again %.1f s later\n",
              static_cast<unsigned long long>(frames), static_cast<double>(frames) * 50.0,
              static_cast<double>(released_seq - hold_seq) / pc.frame_rate_hz);
}
