#include <catch2/catch.hpp>

#include <cmath>

#include "core/amplitude_gate.hpp"

using namespace respgate;

namespace {
constexpr std::int64_t kPeriodNs = 50'000'000;  // 20 Hz

GateInput breathing(std::int64_t k, bool armed = true) {
  GateInput in;
  in.t_ns = k * kPeriodNs;
  // 4 s cycle between 0 and 10 mm above a 100 mm offset.
  in.signal = 100.0 + 5.0 - 5.0 * std::cos(2.0 * M_PI * static_cast<double>(in.t_ns) * 1e-9 / 4.0);
  in.region_points = 1000;
  in.armed = armed;
  return in;
}
}  // namespace

TEST_CASE("gate: holds while learning, then enables exactly inside the window") {
  AmplitudeGateConfig cfg;
  cfg.window_lower = -1.0;
  cfg.window_upper = 3.0;
  cfg.baseline_window_s = 8.0;
  AmplitudeGate gate(cfg);
  int enabled = 0, frames_after_learning = 0;
  for (std::int64_t k = 0; k < 20 * 40; ++k) {
    const GateInput in = breathing(k);
    const GateOutput out = gate.update(in);
    if (in.t_ns < static_cast<std::int64_t>(8e9)) {
      CHECK((out.hold_reasons & kHoldLearning) != 0);
      CHECK_FALSE(out.beam_enable);
      continue;
    }
    ++frames_after_learning;
    const double relative = in.signal - 100.0;  // baseline is the exhale level, 100
    CHECK(out.baseline == Approx(100.0).margin(0.05));
    const bool inside = relative >= -1.0 && relative <= 3.0;
    CHECK(out.beam_enable == inside);
    CHECK(((out.hold_reasons & kHoldOutOfWindow) != 0) == !inside);
    CHECK(out.beam_enable == (out.hold_reasons == 0));
    enabled += out.beam_enable ? 1 : 0;
  }
  // 0..3 mm of a 0..10 mm cosine: about 37% duty cycle.
  const double duty = static_cast<double>(enabled) / frames_after_learning;
  CHECK(duty > 0.3);
  CHECK(duty < 0.45);
}

TEST_CASE("gate: not armed, upstream reasons, NaN and too few points each hold") {
  AmplitudeGateConfig cfg;
  cfg.baseline_window_s = 1.0;
  AmplitudeGate gate(cfg);
  std::int64_t k = 0;
  for (; k < 200; ++k) gate.update(breathing(k));
  // Find an in-window moment first.
  GateInput in = breathing(k);
  while (!gate.update(in).beam_enable) in = breathing(++k);

  GateInput not_armed = breathing(++k, false);
  not_armed.signal = in.signal;
  CHECK(gate.update(not_armed).hold_reasons & kHoldNotArmed);

  GateInput upstream = in;
  upstream.t_ns = breathing(++k).t_ns;
  upstream.upstream = kHoldNoCouch;
  const GateOutput o1 = gate.update(upstream);
  CHECK_FALSE(o1.beam_enable);
  CHECK(o1.hold_reasons & kHoldNoCouch);

  GateInput nan = in;
  nan.t_ns = breathing(++k).t_ns;
  nan.signal = std::nan("");
  const GateOutput o2 = gate.update(nan);
  CHECK_FALSE(o2.beam_enable);
  CHECK(o2.hold_reasons & kHoldLowQuality);

  GateInput sparse = in;
  sparse.t_ns = breathing(++k).t_ns;
  sparse.region_points = 10;
  CHECK(gate.update(sparse).hold_reasons & kHoldLowQuality);

  // And back: the same in-window input enables again.
  in.t_ns = breathing(++k).t_ns;
  CHECK(gate.update(in).beam_enable);
}

#include "core/breathing_rate.hpp"

TEST_CASE("breathing rate: a noisy 12/min breath reads 12/min, in mm and in ml alike") {
  for (const double scale : {1.0, 40.0}) {  // 4 mm or 160 ml peak to peak
    BreathingRateEstimator rate;
    std::uint64_t state = 12345;
    for (std::int64_t k = 0; k < 20 * 60; ++k) {
      const double t_s = static_cast<double>(k) / 20.0;
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const double noise = (static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5) * 0.6;
      rate.update(k * kPeriodNs, scale * (2.0 - 2.0 * std::cos(2.0 * M_PI * t_s / 5.0) + noise));
    }
    CHECK(rate.rate_bpm() == Approx(12.0).epsilon(0.03));
  }
}

TEST_CASE("breathing rate: unknown (0) before two cycles") {
  BreathingRateEstimator rate;
  for (std::int64_t k = 0; k < 20 * 4; ++k) rate.update(k * kPeriodNs, std::sin(static_cast<double>(k) / 20.0));
  CHECK(rate.rate_bpm() == 0.0);
}
