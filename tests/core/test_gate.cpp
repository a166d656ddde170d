// The gate state machine: every hold reason it owns is triggered and released; amplitude and
// phase gating, hysteresis, prediction, and a cough holds within one frame.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/gate.hpp"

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
  r.breathe_for(40.0, 5.0);  // the patient sank 5 mm... or rose: the whole curve moved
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
