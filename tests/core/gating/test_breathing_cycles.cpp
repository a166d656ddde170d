#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "core/gating/breathing_cycles.hpp"
#include "core/gating/periodicity_filter.hpp"

using namespace respgate;

namespace {
constexpr double kRateHz = 20.0;
std::int64_t t_of(int k) { return static_cast<std::int64_t>(k * 1e9 / kRateHz); }
// Lujan-like breath: end of inhale (peak) at t = 0, period p, amplitude a.
double breath(double t_s, double period_s, double amplitude) {
  const double c = std::cos(M_PI * t_s / period_s);
  return amplitude * c * c * c * c;
}
std::uint64_t g_rng = 99;
double noise(double sigma) {
  g_rng = g_rng * 6364136223846793005ull + 1442695040888963407ull;
  return sigma * (static_cast<double>(g_rng >> 11) / 9007199254740992.0 - 0.5) * 3.46;
}
}  // namespace

TEST_CASE("cycles: period, amplitude, rate and phase of a noisy regular breath") {
  CycleDetector d;
  int completed = 0;
  double phase_at_peak = -1, phase_at_half = -1;
  for (int k = 0; k < 20 * 60; ++k) {
    const double t = k / kRateHz;
    if (d.update(t_of(k), breath(t, 4.0, 10.0) + noise(0.2))) ++completed;
    // Peaks at t = 4n; confirmation comes a little later. Sample the phase at t = 40 + 0.05 and 42.
    if (k == 20 * 40 + 1) phase_at_peak = d.phase(t_of(k));
    if (k == 20 * 42) phase_at_half = d.phase(t_of(k));
  }
  CHECK(completed >= 13);
  CHECK(d.median_period_s() == Approx(4.0).margin(0.1));
  CHECK(d.median_amplitude() == Approx(10.0).margin(0.8));
  CHECK(d.rate_bpm() == Approx(15.0).margin(0.4));
  INFO("phase just after an end of inhale " << phase_at_peak << ", half a period later " << phase_at_half);
  CHECK((phase_at_peak < 0.05 || phase_at_peak > 0.97));  // may not be confirmed yet
  CHECK(phase_at_half == Approx(0.5).margin(0.05));
}

TEST_CASE("cycles: noise alone is not breathing") {
  CycleDetector d;
  int completed = 0;
  for (int k = 0; k < 20 * 60; ++k) completed += d.update(t_of(k), noise(0.3)) ? 1 : 0;
  CHECK(completed == 0);
  CHECK(std::isnan(d.phase(t_of(1200))));
}

TEST_CASE("periodicity: learning, regular, a cough holds in that frame, N regular cycles release") {
  CycleDetector d;
  PeriodicityFilter f;  // 3 regular cycles
  Regularity r = Regularity::kLearning;
  int k = 0;
  const auto step = [&](double value) {
    const bool c = d.update(t_of(k), value);
    r = f.update(d, c, t_of(k), value);
    ++k;
  };
  for (; k < 20 * 6;) step(breath(k / kRateHz, 4.0, 10.0));
  CHECK(r == Regularity::kLearning);
  for (; k < 20 * 30;) step(breath(k / kRateHz, 4.0, 10.0) + noise(0.2));
  REQUIRE(r == Regularity::kRegular);

  // A cough: a sharp rise far above the end-of-inhale level. Irregular in the same frame.
  step(breath(k / kRateHz, 4.0, 10.0) + 12.0);
  CHECK(r == Regularity::kIrregular);
  // Regular breathing again: released only after three completed regular cycles.
  const int cough_k = k;
  int released_k = -1;
  for (; k < cough_k + 20 * 30;) {
    step(breath(k / kRateHz, 4.0, 10.0) + noise(0.2));
    if (r == Regularity::kRegular && released_k < 0) released_k = k;
  }
  REQUIRE(released_k > 0);
  const double held_s = (released_k - cough_k) / kRateHz;
  INFO("released " << held_s << " s after the cough");
  CHECK(held_s > 2.0 * 4.0);  // at least three cycles: the one in progress does not count in full
  CHECK(held_s < 5.0 * 4.0);
}

TEST_CASE("periodicity: a cycle twice as long, or a breath hold, is irregular") {
  CycleDetector d;
  PeriodicityFilter f;
  Regularity r = Regularity::kLearning;
  int k = 0;
  double t_s = 0.0, phase_start = 0.0, period = 4.0;
  const auto step = [&](double value) {
    const bool c = d.update(t_of(k), value);
    r = f.update(d, c, t_of(k), value);
    ++k;
    t_s = k / kRateHz;
  };
  for (; k < 20 * 30;) step(breath(t_s, period, 10.0));
  REQUIRE(r == Regularity::kRegular);
  // One long cycle of 8 s.
  phase_start = t_s - std::fmod(t_s, 4.0) + 4.0;
  while (t_s < phase_start) step(breath(t_s, 4.0, 10.0));
  bool irregular = false;
  while (t_s < phase_start + 8.0 + 2.0) {
    step(breath(t_s - phase_start, 8.0, 10.0));
    irregular = irregular || r == Regularity::kIrregular;
  }
  CHECK(irregular);
}

TEST_CASE("periodicity: an unplanned breath hold is irregular as soon as it leaves the expected course") {
  CycleDetector d;
  PeriodicityFilter f;  // overdue after 2 periods
  Regularity r = Regularity::kLearning;
  int k = 0;
  const auto step = [&](double value) {
    r = f.update(d, d.update(t_of(k), value), t_of(k), value);
    ++k;
  };
  for (; k < 20 * 30;) step(breath(k / kRateHz, 4.0, 10.0));
  REQUIRE(r == Regularity::kRegular);
  // t = 30 s is mid-exhale of a 4 s cycle; hold the exhale level from t = 31 s on.
  for (; k < 20 * 31;) step(breath(k / kRateHz, 4.0, 10.0));
  int irregular_at = -1;
  for (; k < 20 * 45; ++k) {
    const double v = 0.0;
    r = f.update(d, d.update(t_of(k), v), t_of(k), v);
    if (r == Regularity::kIrregular && irregular_at < 0) irregular_at = k;
  }
  REQUIRE(irregular_at > 0);
  // The next inhale should have started by 31 s: the flat signal departs from the previous
  // cycle's course within a fraction of a second, well before the end of inhale is overdue
  // (2 periods after the last one at 28 s).
  const double irregular_s = irregular_at / kRateHz;
  INFO("irregular at " << irregular_s << " s");
  CHECK(irregular_s > 31.0);
  CHECK(irregular_s < 32.0);
}

TEST_CASE("periodicity: a new steady rate becomes the reference after N agreeing cycles") {
  CycleDetector d;
  PeriodicityFilter f;
  Regularity r = Regularity::kLearning;
  int k = 0;
  const auto step = [&](double value) {
    r = f.update(d, d.update(t_of(k), value), t_of(k), value);
    ++k;
  };
  for (; k < 20 * 40;) step(breath(k / kRateHz, 4.0, 10.0));
  REQUIRE(r == Regularity::kRegular);
  const int change = k;
  bool was_irregular = false;
  for (; k < change + 20 * 60;) {
    step(breath((k - change) / kRateHz, 6.0, 10.0));
    was_irregular = was_irregular || r == Regularity::kIrregular;
  }
  CHECK(was_irregular);
  CHECK(r == Regularity::kRegular);
}
