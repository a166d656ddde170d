// The gate state machine: every hold reason it owns is triggered and released; amplitude and
// phase gating, hysteresis, prediction, and a cough holds within one frame.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/gating/gate.hpp"

using namespace respgate;

namespace {
constexpr double kRateHz = 20.0;
std::int64_t t_of(int k) { return static_cast<std::int64_t>(k * 1e9 / kRateHz); }
double breath(double t_s, double period_s = 4.0, double amplitude = 10.0) {
  const double c = std::cos(M_PI * t_s / period_s);
  return amplitude * c * c * c * c;  // end of inhale at t = 0, 4, 8, ...
}
double true_phase(double t_s, double period_s = 4.0) { return std::fmod(t_s, period_s) / period_s; }

struct Run {
  Gate gate;
  int k = 0;
  GateOutput out;
  explicit Run(GateConfig c = {}) : gate(c) {}
  GateOutput step(double value, bool armed = true, HoldMask upstream = 0, std::uint32_t points = 1000) {
    GateInput in;
    in.t_ns = t_of(k++);
    in.signal = value;
    in.armed = armed;
    in.upstream = upstream;
    in.region_points = points;
    out = gate.update(in);
    return out;
  }
  double t() const { return k / kRateHz; }
  void breathe_for(double seconds, double offset = 0.0) {
    const int end = k + static_cast<int>(seconds * kRateHz);
    while (k < end) step(breath(t()) + offset);
  }
};
}  // namespace

TEST_CASE("gate: learning first, then the beam follows the window around the end-exhale baseline") {
  GateConfig cfg;
  cfg.window_lower = -1.0;
  cfg.window_upper = 3.0;
  Run r(cfg);
  r.step(breath(0));
  CHECK((r.out.hold_reasons & kHoldLearning) != 0);
  r.breathe_for(8.0);
  CHECK((r.out.hold_reasons & kHoldLearning) != 0);  // two cycles are not enough
  r.breathe_for(10.0);
  REQUIRE(r.gate.state() == Gate::State::kTracking);
  int on = 0, frames = 0;
  for (int j = 0; j < 20 * 20; ++j) {
    const double v = breath(r.t());
    r.step(v);
    ++frames;
    CHECK(r.out.baseline == Approx(0.0).margin(0.05));
    if (r.out.beam_enable) {
      ++on;
      CHECK(v <= 3.0 + cfg.hysteresis + 1e-9);  // never on outside the widened window
    }
    if (v > 3.5) CHECK_FALSE(r.out.beam_enable);
    CHECK(r.out.beam_enable == (r.out.hold_reasons == 0));
  }
  const double duty = static_cast<double>(on) / frames;
  INFO("duty cycle " << duty);
  CHECK(duty > 0.4);
  CHECK(duty < 0.8);
}

TEST_CASE("gate: not armed, low quality and upstream reasons hold, and release") {
  Run r;
  r.breathe_for(30.0);
  REQUIRE(r.gate.state() == Gate::State::kTracking);
  while (!r.out.beam_enable) r.step(breath(r.t()));
  CHECK(r.step(breath(r.t()), false).hold_reasons & kHoldNotArmed);
  CHECK(r.step(std::nan("")).hold_reasons & kHoldLowQuality);
  CHECK(r.step(breath(r.t()), true, 0, 5).hold_reasons & kHoldLowQuality);
  CHECK(r.step(breath(r.t()), true, kHoldNoFreshFrame).hold_reasons & kHoldNoFreshFrame);
  CHECK(r.step(breath(r.t()), true, kHoldCouchMoved).hold_reasons & kHoldCouchMoved);
  bool back = false;
  for (int j = 0; j < 80 && !back; ++j) back = r.step(breath(r.t())).beam_enable;
  CHECK(back);
}

TEST_CASE("gate: a cough holds within one frame; N regular cycles release it") {
  Run r;
  r.breathe_for(30.0);
  while (!r.out.beam_enable) r.step(breath(r.t()));
  // The cough: the surface jumps 8 mm within one frame.
  r.step(breath(r.t()) + 8.0);
  CHECK_FALSE(r.out.beam_enable);
  CHECK((r.out.hold_reasons & kHoldIrregular) != 0);
  const double cough_t = r.t();
  while (r.gate.state() != Gate::State::kTracking && r.t() < cough_t + 40.0) r.step(breath(r.t()));
  CHECK(r.gate.state() == Gate::State::kTracking);
  INFO("tracking again " << r.t() - cough_t << " s after the cough");
  CHECK(r.t() - cough_t > 8.0);
}

TEST_CASE("gate: baseline drift holds until the baseline is reset") {
  GateConfig cfg;
  cfg.max_baseline_drift = 3.0;
  Run r(cfg);
  r.breathe_for(30.0);
  REQUIRE(r.gate.state() == Gate::State::kTracking);
  r.breathe_for(40.0, 5.0);                         // the patient sank 5 mm... or rose: the whole curve moved
  CHECK(r.gate.state() == Gate::State::kTracking);  // regular again at the new level
  CHECK((r.out.hold_reasons & kHoldBaselineDrift) != 0);
  r.gate.reset_baseline();
  r.breathe_for(4.0, 5.0);
  CHECK((r.out.hold_reasons & kHoldBaselineDrift) == 0);
}

TEST_CASE("gate: window in percent of the amplitude") {
  GateConfig cfg;
  cfg.window_unit = WindowUnit::kPercentOfAmplitude;
  cfg.window_lower = -10.0;
  cfg.window_upper = 30.0;
  cfg.hysteresis = 0.0;
  Run r(cfg);
  r.breathe_for(30.0);
  for (int j = 0; j < 160; ++j) {
    const double v = breath(r.t());
    r.step(v);
    if (r.out.beam_enable) CHECK(v <= 3.0 + 0.6);  // 30% of ~10 mm, with the amplitude estimate's noise
  }
}

TEST_CASE("gate: phase gating enables only inside the phase window") {
  GateConfig cfg;
  cfg.mode = GateMode::kPhase;
  cfg.phase_lower = 0.4;
  cfg.phase_upper = 0.6;
  Run r(cfg);
  r.breathe_for(30.0);
  int on = 0;
  for (int j = 0; j < 20 * 20; ++j) {
    const double phase = true_phase(r.t());
    r.step(breath(r.t()));
    if (r.out.beam_enable) {
      ++on;
      CHECK(phase >= 0.4 - 0.03);
      CHECK(phase <= 0.6 + 0.03);
    }
  }
  CHECK(on > 20 * 20 * 0.15);
}

TEST_CASE("gate: hysteresis keeps an edge-sitting signal from chattering") {
  const auto transitions = [](double hysteresis) {
    GateConfig cfg;
    cfg.hysteresis = hysteresis;
    cfg.window_upper = 3.0;
    Run r(cfg);
    r.breathe_for(30.0);
    int changes = 0;
    bool last = r.out.beam_enable;
    std::uint64_t s = 5;
    for (int j = 0; j < 20 * 40; ++j) {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      const double noise = (static_cast<double>(s >> 11) / 9007199254740992.0 - 0.5) * 2.0;  // +-1 mm
      r.step(breath(r.t()) + noise);
      changes += r.out.beam_enable != last ? 1 : 0;
      last = r.out.beam_enable;
    }
    return changes;
  };
  const int with = transitions(1.0), without = transitions(0.0);
  INFO("beam transitions in 40 s: " << with << " with hysteresis, " << without << " without");
  CHECK(with <= 24);  // about two per cycle
  CHECK(without > with);
}

TEST_CASE("gate: prediction over the LINAC's delay beats using the latest sample") {
  for (const double horizon_s : {0.1, 0.2, 0.3}) {
    GateConfig cfg;
    cfg.prediction_horizon_s = horizon_s;
    Run r(cfg);
    r.breathe_for(30.0);
    double err_predicted = 0, err_naive = 0;
    int n = 0;
    for (int j = 0; j < 20 * 30; ++j) {
      const double now = breath(r.t());
      r.step(now);
      const double future = breath(r.t() - 1.0 / kRateHz + horizon_s);
      err_predicted += (r.out.predicted - future) * (r.out.predicted - future);
      err_naive += (now - future) * (now - future);
      ++n;
    }
    const double rms_pred = std::sqrt(err_predicted / n), rms_naive = std::sqrt(err_naive / n);
    INFO("horizon " << horizon_s << " s: RMS error " << rms_pred << " mm predicted, " << rms_naive << " mm without");
    CHECK(rms_pred < 0.5 * rms_naive);
  }
}

TEST_CASE("gate: after a stall it holds with requalifying until a complete regular cycle on fresh samples") {
  // Stalls that end at different points of the cycle (end of inhale at 0, 4, 8 s, ...).
  for (const double resume_phase : {0.0, 0.1, 0.3, 0.5, 0.7, 0.9}) {
    GateConfig cfg;
    cfg.window_lower = -1.0;
    cfg.window_upper = 12.0;  // the whole breath: on whenever qualified
    Run r(cfg);
    r.breathe_for(24.0);
    REQUIRE(r.gate.state() == Gate::State::kTracking);
    REQUIRE(r.out.qualified);
    const double baseline = r.out.baseline;
    // A 2 s stall (no samples), resuming at the given phase.
    const double resume_s = std::ceil(r.t() / 4.0) * 4.0 + 4.0 * resume_phase + 2.0;
    r.k = static_cast<int>(resume_s * kRateHz);
    r.gate.requalify();
    CHECK(r.gate.requalifying());
    double requalified_after_s = -1.0;
    while (r.t() < resume_s + 16.0) {
      r.step(breath(r.t()));
      CHECK(r.out.baseline == Approx(baseline).margin(0.05));  // the learned baseline is kept
      if (r.gate.requalifying()) {
        CHECK((r.out.hold_reasons & kHoldRequalifying) != 0);
        CHECK_FALSE(r.out.beam_enable);
        CHECK_FALSE(r.out.qualified);
      } else if (requalified_after_s < 0) {
        requalified_after_s = r.t() - resume_s;
      }
    }
    INFO("resumed at phase " << resume_phase << ", re-qualified after " << requalified_after_s << " s");
    // A complete cycle (4 s) seen after the stall, at most two periods and the confirmation.
    CHECK(requalified_after_s >= 4.0);
    CHECK(requalified_after_s <= 9.0);
    CHECK(r.out.qualified);
    CHECK(r.gate.state() == Gate::State::kTracking);
  }
}

TEST_CASE("gate: an irregular first cycle after a stall keeps it held") {
  GateConfig cfg;
  cfg.window_upper = 12.0;
  Run r(cfg);
  r.breathe_for(24.0);
  REQUIRE(r.out.qualified);
  r.k += 40;
  r.gate.requalify();
  r.breathe_for(6.0);
  r.breathe_for(3.0, 8.0);  // the patient moved during the stall: far from the learned course
  r.breathe_for(4.0);
  CHECK_FALSE(r.out.qualified);
  CHECK((r.out.hold_reasons & (kHoldRequalifying | kHoldIrregular)) != 0);
}

TEST_CASE("gate: qualified while tracking; out of window and not armed do not break it") {
  GateConfig cfg;
  cfg.window_lower = -1.0;
  cfg.window_upper = 3.0;
  Run r(cfg);
  r.breathe_for(24.0);
  int completed = 0;
  for (int j = 0; j < 12 * 20; ++j) {
    r.step(breath(r.t()), j < 6 * 20);
    CHECK(r.out.qualified);
    if (r.out.cycle_completed) ++completed;
  }
  CHECK(completed == 3);  // one per 4 s period
  r.step(std::nan(""));   // no usable surrogate: not qualified
  CHECK_FALSE(r.out.qualified);
}

#include "core/gating/qualification.hpp"

TEST_CASE("qualified_since_seq: the start of the run, then the start of the newest completed cycle") {
  QualificationTracker q;
  CHECK(q.update(1, false, false) == 0);
  CHECK(q.update(2, true, false) == 2);  // the run begins
  CHECK(q.update(3, true, false) == 2);
  CHECK(q.update(4, true, true) == 2);  // a cycle completed: it began (for the run) at 2
  CHECK(q.update(5, true, false) == 2);
  CHECK(q.update(9, true, true) == 4);  // the cycle 4..9 completed
  CHECK(q.update(10, true, false) == 4);
  CHECK(q.update(11, false, false) == 0);  // a break
  CHECK(q.update(12, true, true) == 12);
  CHECK(q.update(13, true, true) == 12);
  CHECK(q.update(14, true, true) == 13);
}

#include "core/gating/stall_detector.hpp"

TEST_CASE("stall detector: a capture gap longer than the timeout, once; late frames are no stall") {
  constexpr std::int64_t kMs = 1'000'000;
  StallDetector s(75 * kMs, 100 * kMs);
  std::int64_t c = 500 * kMs, now = 510 * kMs;
  CHECK_FALSE(s.frame(c, now));                                                       // the first frame
  for (int k = 0; k < 20; ++k) CHECK_FALSE(s.frame(c += 50 * kMs, now += 50 * kMs));  // 20 Hz
  for (int k = 0; k < 5; ++k) CHECK_FALSE(s.frame(c += 50 * kMs, now += 90 * kMs));   // late, but decided
  CHECK_FALSE(s.frame(c += 75 * kMs, now += 75 * kMs));  // one frame lost at 1.5 periods: exactly the timeout
  CHECK(s.frame(c += 100 * kMs, now += 50 * kMs));       // the source skipped
  CHECK_FALSE(s.frame(c += 50 * kMs, now += 50 * kMs));  // once
  CHECK(s.frame(c += 2'000 * kMs, now += 2'000 * kMs));
}

TEST_CASE("stall detector: the daemon suspended while the source buffered its frames") {
  constexpr std::int64_t kMs = 1'000'000;
  StallDetector s(75 * kMs, 100 * kMs);
  std::int64_t c = 0, now = 5 * kMs;
  for (int k = 0; k < 10; ++k) CHECK_FALSE(s.frame(c += 50 * kMs, now += 50 * kMs));
  now += 1'000 * kMs;                  // SIGSTOP for a second, then SIGCONT
  CHECK(s.frame(c += 50 * kMs, now));  // the burst: consecutive capture slots
  for (int k = 0; k < 19; ++k) CHECK_FALSE(s.frame(c += 50 * kMs, now += 1 * kMs));
  s.decided(now += 80 * kMs);  // no frame: a no_fresh_frame decision
  CHECK_FALSE(s.frame(c += 55 * kMs, now += 50 * kMs));
  now += 1'000 * kMs;                             // suspended again; on SIGCONT the loop
  s.decided(now);                                 // first holds for want of a frame,
  CHECK(s.frame(c += 50 * kMs, now += 1 * kMs));  // and the burst's first frame re-qualifies
  CHECK_FALSE(s.frame(c += 50 * kMs, now += 1 * kMs));
}
