// A long randomised simulated run (several sessions: cycle-to-cycle variation, a cough, a
// switch of breathing type, each at random times) through the whole pipeline and gate: the
// beam is never enabled while the true signal is outside the window by more than the
// tolerance. The truth is put in the surrogate's units by a least-squares gain and offset
// over the session (the surrogate is the abdomen plane's mean rise, smaller than the crest).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"

using namespace respgate;

TEST_CASE("randomised sessions: the beam is never on while the true signal is outside the window") {
  constexpr double kToleranceMm = 1.0;  // noise of the surrogate and of the baseline estimate
  constexpr double kSessionS = 150.0;
  std::mt19937_64 rng(2026);
  int sessions = 0;
  long beam_on_frames = 0, violations = 0;
  for (int s = 0; s < 3; ++s) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    PhantomConfig pc;
    pc.realtime_pacing = false;
    pc.seed = rng();
    pc.rate_bpm = 10.0 + 10.0 * u(rng);
    pc.thorax_amplitude_mm = 3.0 + 5.0 * u(rng);
    pc.abdomen_amplitude_mm = 6.0 + 8.0 * u(rng);
    pc.cycle_variation = 0.15;
    pc.cough_at_s = 40.0 + 60.0 * u(rng);
    pc.cough_mm = 8.0 + 8.0 * u(rng);
    pc.switch_breathing_after_s = 60.0 + 60.0 * u(rng);
    SimPhantom phantom(pc);
    PipelineConfig config;
    Pipeline pipeline(phantom.intrinsics(), config);
    Frame frame;
    frame.resize(pc.width, pc.height);
    FrameResult r;
    struct Sample {
      double truth, measured;
      bool on;
    };
    std::vector<Sample> samples;
    for (int k = 0; k < static_cast<int>(kSessionS * pc.frame_rate_hz); ++k) {
      REQUIRE(phantom.read(frame, std::chrono::milliseconds(100)) == ReadStatus::kFrame);
      frame.capture_ns = static_cast<std::int64_t>(static_cast<double>(frame.seq) / pc.frame_rate_hz * 1e9);
      pipeline.process(frame, true, 0, r);
      if (r.region_count < 2 || !std::isfinite(r.regions[1].displacement_mm)) continue;
      samples.push_back({frame.truth[1], r.regions[1].displacement_mm, r.beam_enable});
    }
    // measured = gain * truth + offset, by least squares.
    double st = 0, sm = 0, stt = 0, stm = 0;
    for (const auto& x : samples)
      st += x.truth, sm += x.measured, stt += x.truth * x.truth, stm += x.truth * x.measured;
    const auto n = static_cast<double>(samples.size());
    const double gain = (n * stm - st * sm) / (n * stt - st * st);
    REQUIRE(gain > 0.2);
    const double lower = config.gate.window_lower - config.gate.hysteresis - kToleranceMm;
    const double upper = config.gate.window_upper + config.gate.hysteresis + kToleranceMm;
    long on = 0, bad = 0;
    for (const auto& x : samples) {
      if (!x.on) continue;
      ++on;
      const double true_relative = gain * x.truth;  // the truth's exhale level is 0
      if (true_relative < lower || true_relative > upper) ++bad;
    }
    INFO("session " << s << ": rate " << pc.rate_bpm << "/min, abdomen " << pc.abdomen_amplitude_mm << " mm, cough at "
                    << pc.cough_at_s << " s, switch at " << pc.switch_breathing_after_s << " s: gain " << gain << ", "
                    << on << " frames beam on, " << bad << " outside the window");
    CHECK(bad == 0);
    CHECK(on > 200);
    beam_on_frames += on;
    violations += bad;
    ++sessions;
  }
  std::printf(
      "randomised gating: %d sessions of %.0f s, %ld beam-on frames, %ld with the true signal outside the window "
      "(tolerance %.1f mm)\n",
      sessions, kSessionS, beam_on_frames, violations, kToleranceMm);
}
