// The periodicity filter on the variation every breather has: a breath that comes a little
// early is judged when its cycle completes, not flagged off course while it rises; a single
// odd cycle holds until the next regular one. A cough still holds at once, whether it jumps
// in one frame or rises over several, at end of exhale or in the middle of a rise.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "core/gating/breathing_cycles.hpp"
#include "core/gating/periodicity_filter.hpp"

using namespace respgate;

namespace {
constexpr double kRateHz = 20.0;
constexpr double kAmplitude_mm = 10.0;
std::int64_t t_of(int k) { return static_cast<std::int64_t>(k * 1e9 / kRateHz); }

enum class Shape { kSine, kDwellAtExhale };

// Breathing with these cycle periods in turn (end of inhale at each cycle's start), one value
// per frame, with a small deterministic ripple as noise.
std::vector<double> breathing(const std::vector<double>& periods_s, Shape shape = Shape::kDwellAtExhale) {
  std::vector<double> values;
  double start_s = 0.0;
  for (const double period_s : periods_s) {
    for (int k = static_cast<int>(std::ceil(start_s * kRateHz)); k / kRateHz < start_s + period_s; ++k) {
      const double u = (k / kRateHz - start_s) / period_s;
      const double c = std::cos(M_PI * u);
      const double rise = shape == Shape::kSine ? c * c : c * c * c * c;
      values.push_back(kAmplitude_mm * rise + 0.05 * std::sin(1.7 * k));
    }
    start_s += period_s;
  }
  return values;
}

std::vector<double> regular_periods(int cycles, double period_s = 4.0) {
  return std::vector<double>(static_cast<std::size_t>(cycles), period_s);
}

struct Run {
  CycleDetector cycles;
  PeriodicityFilter filter;
  std::vector<Regularity> verdicts;
  std::vector<int> completed_at;  // frames that completed a cycle

  void feed(const std::vector<double>& values) {
    for (const double v : values) step(v);
  }
  Regularity step(double value) {
    const int k = static_cast<int>(verdicts.size());
    const bool c = cycles.update(t_of(k), value);
    if (c) completed_at.push_back(k);
    verdicts.push_back(filter.update(cycles, c, t_of(k), value));
    return verdicts.back();
  }
  [[nodiscard]] int irregular_frames(int from) const {
    int n = 0;
    for (std::size_t k = static_cast<std::size_t>(from); k < verdicts.size(); ++k)
      n += verdicts[k] == Regularity::kIrregular;
    return n;
  }
};

// A run that has learnt ten regular cycles and ends at an end of inhale.
Run learnt_run() {
  Run run;
  run.feed(breathing(regular_periods(10)));
  REQUIRE(run.verdicts.back() == Regularity::kRegular);
  return run;
}

int frames_of(const std::vector<double>& periods_s) {
  double s = 0.0;
  for (const double p : periods_s) s += p;
  return static_cast<int>(s * kRateHz);
}

}  // namespace

TEST_CASE("variation: a breath 25 % early is not off course while it rises") {
  std::vector<double> periods = regular_periods(10);
  periods.push_back(3.0);  // this cycle is short: the next breath comes 1 s early
  for (const double p : regular_periods(6)) periods.push_back(p);
  for (const Shape shape : {Shape::kSine, Shape::kDwellAtExhale}) {
    Run run;
    run.feed(breathing(periods, shape));
    const int learnt = frames_of(regular_periods(6));
    REQUIRE(run.verdicts[static_cast<std::size_t>(learnt)] == Regularity::kRegular);
    CHECK(run.irregular_frames(learnt) == 0);
  }
}

TEST_CASE("variation: one odd cycle holds until the next regular cycle completes") {
  std::vector<double> periods = regular_periods(10);
  periods.push_back(5.6);  // 40 % long: beyond the period tolerance
  for (const double p : regular_periods(6)) periods.push_back(p);
  Run run;
  run.feed(breathing(periods));
  const int learnt = frames_of(regular_periods(6));
  const int held = run.irregular_frames(learnt);
  INFO("held " << held / kRateHz << " s");
  CHECK(run.filter.last_irregular_cause() == IrregularCause::kOddPeriod);
  CHECK(held > 0);
  // Released by the cycle after the odd one: at most a little over one period held.
  CHECK(held / kRateHz <= 4.0 * 1.25);
}

TEST_CASE("variation: a cough rising over three frames at end of exhale holds at once, for three cycles") {
  Run run = learnt_run();
  // 10 regular cycles end at an end of inhale; 2.5 s on is the end-exhale dwell.
  std::vector<double> next = breathing(regular_periods(8));
  const auto at = static_cast<std::size_t>(2.5 * kRateHz);
  const double rise_mm[] = {3.0, 6.0, 8.0, 6.0, 3.0};
  for (std::size_t j = 0; j < 5; ++j) next[at + j] += rise_mm[j];
  const int cough_k = static_cast<int>(run.verdicts.size() + at);
  run.feed(next);
  int first_irregular = -1;
  for (int k = cough_k; k < cough_k + 5 && first_irregular < 0; ++k)
    if (run.verdicts[static_cast<std::size_t>(k)] == Regularity::kIrregular) first_irregular = k;
  INFO("held from frame " << first_irregular - cough_k << " of the cough");
  REQUIRE(first_irregular >= 0);
  CHECK(first_irregular - cough_k <= 1);
  const int held = run.irregular_frames(cough_k);
  CHECK(held / kRateHz > 2.0 * 4.0);  // not the one cycle of an odd cycle: three
}

TEST_CASE("variation: a cough in the middle of a breath's rise holds at once") {
  Run run = learnt_run();
  std::vector<double> next = breathing(regular_periods(4));
  // The next breath rises through its middle about 3.7 s after the end of inhale.
  const auto at = static_cast<std::size_t>(3.7 * kRateHz);
  next[at] += 8.0;
  const int cough_k = static_cast<int>(run.verdicts.size() + at);
  run.feed(next);
  CHECK(run.verdicts[static_cast<std::size_t>(cough_k)] == Regularity::kIrregular);
}
