// Breath-hold gating (DIBH) through the gate: the safety behaviour of each state and the hold
// counts. The surrogate is synthetic: free breathing of 5 mm around an end-exhale baseline of
// 0, then holds at a level above it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/gating/beam_permit.hpp"
#include "core/gating/gate.hpp"
#include "core/gating/qualification.hpp"
#include "tests/support/allocation_counter.hpp"

using namespace respgate;

namespace {
constexpr double kRateHz = 20.0;
constexpr int kSettlingFrames = 40;  // 2 s at 20 Hz (BreathHoldParams default)

double breath(double t_s) {
  const double c = std::cos(M_PI * t_s / 4.0);
  return 5.0 * c * c * c * c;  // ends of inhale at 0, 4, 8 s, ..., ends of exhale between
}

GateConfig breath_hold_config() {
  GateConfig c;
  c.mode = GateMode::kBreathHold;
  return c;  // band +8 .. +12, settling 2 s, tolerance 1, max hold 25 s
}

struct Run {
  Gate gate;
  int k = 0;
  GateOutput out;
  explicit Run(GateConfig c = breath_hold_config()) : gate(c) {}
  double t() const { return k / kRateHz; }
  GateOutput step(double value, bool armed = true, HoldMask upstream = 0) {
    GateInput in;
    in.t_ns = static_cast<std::int64_t>(k++ * 1e9 / kRateHz);
    in.signal = value;
    in.armed = armed;
    in.upstream = upstream;
    in.region_points = 1000;
    out = gate.update(in);
    return out;
  }
  void breathe_for(double seconds) {
    const int end = k + static_cast<int>(seconds * kRateHz);
    while (k < end) {
      step(breath(t()));
      REQUIRE_FALSE(out.beam_enable);  // never during free breathing
    }
  }
  // From end of exhale up to level in 1 s.
  void inhale_to(double level) {
    for (int j = 1; j <= 20; ++j) {
      step(level * j / 20.0);
      if (out.relative_signal < 8.0) REQUIRE_FALSE(out.beam_enable);
    }
  }
  void learn() {
    breathe_for(40.0);
    while (breath(t()) > 0.05) step(breath(t()));  // to the end of an exhale
    REQUIRE((out.hold_reasons & kHoldNoBaseline) == 0);
  }
  // Holds the level for frames frames; returns the frames with the beam on.
  int hold(double level, int frames) {
    int on = 0;
    for (int j = 0; j < frames; ++j) on += step(level).beam_enable ? 1 : 0;
    return on;
  }
};
}  // namespace

TEST_CASE("breath hold: never enabled before the free-breathing baseline is known") {
  Run r;
  // The patient holds at once: no baseline was learned, whatever the level does.
  for (int j = 0; j < 30 * 20; ++j) {
    r.step(10.0);
    REQUIRE_FALSE(r.out.beam_enable);
    REQUIRE((r.out.hold_reasons & kHoldNoBaseline) != 0);
    REQUIRE(r.out.breath_hold.state == BreathHoldState::kNoBaseline);
  }
  r.step(std::nan(""));  // nor without a usable sample
  CHECK(r.out.breath_hold.state == BreathHoldState::kNoBaseline);
  CHECK((r.out.hold_reasons & (kHoldNoBaseline | kHoldLowQuality)) == (kHoldNoBaseline | kHoldLowQuality));
  CHECK(describe_hold_reasons(kHoldNoBaseline) == "no_baseline");
}

TEST_CASE("breath hold: never enabled while settling; enabled once stable in the band") {
  Run r;
  r.learn();
  // Into the band and onto a plateau; every level kept, to judge the stability afterwards.
  std::vector<double> levels;
  int first_on = -1;
  for (int j = 1; j <= 20 + 60; ++j) {
    const double level = j <= 20 ? 10.0 * j / 20.0 : 10.0;
    levels.push_back(level);
    r.step(level);
    if (r.out.breath_hold.state == BreathHoldState::kSettling) {
      REQUIRE_FALSE(r.out.beam_enable);
      REQUIRE((r.out.hold_reasons & kHoldSettling) != 0);
    }
    if (r.out.beam_enable && first_on < 0) first_on = static_cast<int>(levels.size()) - 1;
  }
  REQUIRE(first_on >= 0);
  CHECK(r.out.breath_hold.state == BreathHoldState::kInWindow);
  CHECK(r.out.qualified);
  // Stable for the settling time: the samples of the last 2 s (41 of them) in the band and
  // within the tolerance of 1 mm; the frame before did not have such 2 s behind it.
  const auto stable_up_to = [&](int last) {
    double lo = 1e9, hi = -1e9;
    for (int i = last - kSettlingFrames; i <= last; ++i) {
      if (levels[static_cast<std::size_t>(i)] < 8.0 || levels[static_cast<std::size_t>(i)] > 12.0) return false;
      lo = std::min(lo, levels[static_cast<std::size_t>(i)]);
      hi = std::max(hi, levels[static_cast<std::size_t>(i)]);
    }
    return hi - lo <= 1.0;
  };
  CHECK(stable_up_to(first_on));
  CHECK_FALSE(stable_up_to(first_on - 1));
}

TEST_CASE("breath hold: a level that wanders by more than the tolerance never settles") {
  Run r;
  r.learn();
  r.inhale_to(9.0);
  // 8.5 .. 11.5 mm in the band, a swing of 3 mm every 1.6 s: never stable within 1 mm for 2 s.
  for (int j = 0; j < 15 * 20; ++j) {
    r.step(10.0 + 1.5 * std::sin(2.0 * M_PI * j / 32.0));
    REQUIRE_FALSE(r.out.beam_enable);
    REQUIRE((r.out.hold_reasons & kHoldSettling) != 0);
  }
}

TEST_CASE("breath hold: holds in the same frame the level leaves the band, below or above") {
  for (const double outside : {7.9, 12.1}) {
    Run r;
    r.learn();
    r.inhale_to(10.0);
    REQUIRE(r.hold(10.0, 3 * 20) > 0);
    REQUIRE(r.out.beam_enable);
    r.step(outside);
    CHECK_FALSE(r.out.beam_enable);
    CHECK((r.out.hold_reasons & kHoldOutOfWindow) != 0);
    CHECK(r.out.breath_hold.state == (outside < 8.0 ? BreathHoldState::kFreeBreathing : BreathHoldState::kAboveBand));
    // Back in the band: a new hold, which settles again.
    r.step(10.0);
    CHECK_FALSE(r.out.beam_enable);
    CHECK(r.out.breath_hold.state == BreathHoldState::kSettling);
  }
}

TEST_CASE("breath hold: a cough during the hold holds at once") {
  Run r;
  r.learn();
  r.inhale_to(10.0);
  REQUIRE(r.hold(10.0, 3 * 20) > 0);
  REQUIRE(r.out.beam_enable);
  r.step(15.0);  // one frame of a cough
  CHECK_FALSE(r.out.beam_enable);
  CHECK(r.hold(10.0, kSettlingFrames - 1) == 0);  // and it settles afresh
}

TEST_CASE("breath hold: holds at the maximum hold time until the level has left the band") {
  Run r;
  r.learn();
  r.inhale_to(10.0);
  bool exceeded = false;
  for (int j = 0; j < 40 * 20; ++j) {
    r.step(10.0);
    const double hold_s = r.out.breath_hold.hold_s;
    if (hold_s > 25.0) {
      REQUIRE_FALSE(r.out.beam_enable);
      REQUIRE((r.out.hold_reasons & kHoldHoldTimeExceeded) != 0);
      REQUIRE(r.out.breath_hold.state == BreathHoldState::kHoldExceeded);
      REQUIRE(r.out.breath_hold.time_left_s == 0.0);
      exceeded = true;
    } else if (hold_s >= 2.5) {  // settled (the settling began at most 0.25 s after the hold)
      REQUIRE(r.out.beam_enable);
      REQUIRE(r.out.breath_hold.time_left_s == Approx(25.0 - hold_s));
    }
  }
  CHECK(r.out.breath_hold.hold_s == Approx(40.2).margin(1e-6));  // entered at 8 mm, 4 frames before the plateau
  CHECK(exceeded);
  // A dip out of the band ends the hold; the next one may enable again.
  r.step(2.0);
  r.inhale_to(10.0);
  CHECK(r.hold(10.0, kSettlingFrames + 5) > 0);
}

TEST_CASE("breath hold: disarm and upstream reasons win") {
  Run r;
  r.learn();
  r.inhale_to(10.0);
  REQUIRE(r.hold(10.0, 3 * 20) > 0);
  CHECK_FALSE(r.step(10.0, false).beam_enable);
  CHECK((r.out.hold_reasons & kHoldNotArmed) != 0);
  for (const HoldMask upstream : {kHoldCouchMoved, kHoldOverrun, kHoldWatchdog, kHoldFrameGap}) {
    CHECK_FALSE(r.step(10.0, true, upstream).beam_enable);
    CHECK((r.out.hold_reasons & upstream) != 0);
  }
  CHECK(r.step(10.0).beam_enable);  // nothing in the way: the settled hold goes on
}

TEST_CASE("breath hold: a stall holds, and the hold settles again on fresh frames") {
  Run r;
  r.learn();
  r.inhale_to(10.0);
  REQUIRE(r.hold(10.0, 3 * 20) > 0);
  CHECK_FALSE(r.step(std::nan(""), true, kHoldNoFreshFrame).beam_enable);
  r.gate.requalify();
  for (int j = 0; j < kSettlingFrames; ++j) {
    r.step(10.0);
    REQUIRE_FALSE(r.out.beam_enable);
    REQUIRE((r.out.hold_reasons & kHoldRequalifying) != 0);
  }
  r.hold(10.0, 2);
  CHECK(r.out.beam_enable);
  CHECK((r.out.hold_reasons & kHoldRequalifying) == 0);
}

TEST_CASE("breath hold: holds are counted with their durations") {
  Run r;
  r.learn();
  for (int h = 0; h < 3; ++h) {
    r.inhale_to(10.0);
    r.hold(10.0, 20 * 20);
    r.step(0.0);  // breathes out
    r.breathe_for(8.0);
  }
  r.inhale_to(10.0);
  r.hold(10.0, 10);  // too short to settle: not counted
  r.step(0.0);
  CHECK(r.gate.breath_hold().holds() == 3);
  CHECK(r.gate.breath_hold().last_hold_s() == Approx(20.25).margin(1e-6));
  CHECK(r.gate.breath_hold().total_hold_s() == Approx(3 * 20.25).margin(1e-6));
}

TEST_CASE("breath hold: a reference hold sets the band to its mean +- the half-width") {
  GateConfig cfg = breath_hold_config();
  Run r(cfg);
  r.learn();
  r.gate.request_breath_hold_reference(BreathHoldBandBounds{2.0, 30.0, 10.0});
  r.inhale_to(15.0);  // above the configured band
  for (int j = 0; j < 60; ++j) {
    r.step(15.0);
    REQUIRE_FALSE(r.out.beam_enable);
  }
  CHECK_FALSE(r.gate.breath_hold().reference_pending());
  CHECK(r.gate.config().breath_hold.lower == Approx(13.0).margin(0.1));
  CHECK(r.gate.config().breath_hold.upper == Approx(17.0).margin(0.1));
  // The next hold at the reference level settles and enables.
  r.step(0.0);
  r.breathe_for(8.0);
  r.inhale_to(15.0);
  CHECK(r.hold(15.0, kSettlingFrames + 5) > 0);
}

TEST_CASE("breath hold: a reference outside the bounds is not taken; free breathing is no hold") {
  Run r;
  r.learn();
  r.gate.request_breath_hold_reference(BreathHoldBandBounds{5.0, 20.0, 10.0});
  r.breathe_for(20.0);  // end-exhale pauses are stable, but at the baseline
  CHECK(r.gate.breath_hold().reference_pending());
  r.inhale_to(19.0);  // 17 .. 21 would pass the bound of 20
  r.hold(19.0, 60);
  CHECK(r.gate.breath_hold().reference_pending());
  CHECK((r.out.hold_reasons & kHoldTakingReference) != 0);
  CHECK(r.gate.config().breath_hold.lower == 8.0);
}

TEST_CASE("breath hold: after a silent link mid-hold the LINAC's permit waits for the next settled hold") {
  // The gate's decisions through the qualification tracker to the LINAC side's beam permit,
  // as respgated and respgate-linac pass them; the link is silent for 0.5 s during a hold.
  Run r;
  r.learn();
  QualificationTracker tracker;
  BeamPermit permit;
  std::uint64_t seq = 0;
  const auto deliver = [&](bool link_up) {
    ++seq;
    const std::uint64_t since = tracker.update(seq, r.out.qualified, r.out.cycle_completed);
    const std::int64_t t_ns = static_cast<std::int64_t>((r.k - 1) * 1e9 / kRateHz);
    if (link_up) permit.on_decision({1, seq, since, r.out.beam_enable, r.out.hold_reasons, t_ns, 0});
    return permit.permit(t_ns);
  };
  int on_before = 0;
  r.inhale_to(10.0);
  for (int j = 0; j < 4 * 20; ++j) {
    r.step(10.0);
    on_before += deliver(true) ? 1 : 0;
  }
  REQUIRE(on_before > 0);  // the permit followed the settled hold
  for (int j = 0; j < 10; ++j) {
    r.step(10.0);
    REQUIRE(r.out.beam_enable);  // the daemon still enables, but nothing reaches the LINAC:
    const bool on = deliver(false);
    if (j >= 3) CHECK_FALSE(on);  // off from its deadline (150 ms, three frames) on
  }
  // Back: the gate never stopped qualifying in this hold, but the permit needs a hold that
  // settled after the silence.
  for (int j = 0; j < 10 * 20; ++j) {
    r.step(10.0);
    CHECK_FALSE(deliver(true));
  }
  CHECK(permit.off_reason(static_cast<std::int64_t>((r.k - 1) * 1e9 / kRateHz)) == PermitOffReason::kRequalifying);
  r.step(0.0);
  deliver(true);
  r.breathe_for(8.0);
  r.inhale_to(10.0);
  int on_after = 0;
  for (int j = 0; j < 4 * 20; ++j) {
    r.step(10.0);
    on_after += deliver(true) ? 1 : 0;
  }
  CHECK(on_after > 0);
}

TEST_CASE("breath hold: the gate allocates nothing") {
  Run r;
  r.learn();
  t_allocations = 0;
  t_count_allocations = true;
  r.inhale_to(10.0);
  r.hold(10.0, 30 * 20);
  r.step(std::nan(""));
  r.gate.requalify();
  r.gate.reset();
  r.gate.request_breath_hold_reference(BreathHoldBandBounds{2.0, 30.0, 10.0});
  r.hold(10.0, 60);
  t_count_allocations = false;
  CHECK(t_allocations == 0);
}
