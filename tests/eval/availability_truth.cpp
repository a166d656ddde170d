#include "tests/eval/availability_truth.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace respgate::eval {
namespace {

constexpr double kHalfWindow_s = 15.0;
constexpr double kLowPercentile = 0.05, kHighPercentile = 0.95;
constexpr double kRiseShare = 0.6, kFallShare = 0.4;
constexpr double kMaxDeviation = 0.3;
constexpr std::ptrdiff_t kNeighbourCycles = 5;
constexpr double kBaselineMemory_s = 30.0;

double percentile(std::vector<double>& xs, double p) {
  const auto k = static_cast<std::ptrdiff_t>(p * static_cast<double>(xs.size() - 1));
  std::nth_element(xs.begin(), xs.begin() + k, xs.end());
  return xs[static_cast<std::size_t>(k)];
}

double median(std::vector<double> xs) { return percentile(xs, 0.5); }

struct Cycle {
  std::size_t begin = 0, end = 0;
  double period_s = 0.0, peak_mm = 0.0;
};

std::vector<Cycle> find_cycles(const std::vector<double>& truth, const std::vector<double>& low,
                               const std::vector<double>& high, double frame_rate_hz) {
  std::vector<std::size_t> starts;
  bool armed = false;  // fell below the fall threshold since the last start
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double range = high[i] - low[i];
    if (truth[i] < low[i] + kFallShare * range) armed = true;
    if (armed && truth[i] > low[i] + kRiseShare * range) {
      starts.push_back(i);
      armed = false;
    }
  }
  std::vector<Cycle> cycles;
  for (std::size_t k = 0; k + 1 < starts.size(); ++k) {
    Cycle c{starts[k], starts[k + 1], static_cast<double>(starts[k + 1] - starts[k]) / frame_rate_hz, 0.0};
    for (std::size_t i = c.begin; i < c.end; ++i) c.peak_mm = std::max(c.peak_mm, truth[i] - low[i]);
    cycles.push_back(c);
  }
  return cycles;
}

// Per frame, the median of the lowest values of the truth's cycles that ended in the last
// kBaselineMemory_s (where none has, the level stays as it is): the end of exhale as a gate
// sees it, from what has been, on the noise-free truth.
void follow_recent_exhale_ends(const std::vector<double>& truth, const std::vector<Cycle>& cycles, double frame_rate_hz,
                               std::vector<double>& level) {
  const auto memory = static_cast<std::size_t>(kBaselineMemory_s * frame_rate_hz);
  std::vector<double> recent;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    recent.clear();
    for (const Cycle& c : cycles)
      if (c.end <= i && c.end + memory > i)
        recent.push_back(*std::min_element(truth.begin() + static_cast<std::ptrdiff_t>(c.begin),
                                           truth.begin() + static_cast<std::ptrdiff_t>(c.end)));
    if (!recent.empty()) level[i] = median(recent);
  }
}

bool within(double x, double reference) { return std::abs(x / reference - 1.0) <= kMaxDeviation; }

}  // namespace

TruthJudgement judge_truth(const std::vector<double>& truth, double frame_rate_hz) {
  const auto n = static_cast<std::ptrdiff_t>(truth.size());
  const auto half = static_cast<std::ptrdiff_t>(kHalfWindow_s * frame_rate_hz);
  TruthJudgement j;
  j.end_exhale_level.resize(truth.size());
  j.regular.assign(truth.size(), true);
  std::vector<double> high(truth.size()), window;
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    window.assign(truth.begin() + std::max<std::ptrdiff_t>(0, i - half),
                  truth.begin() + std::min<std::ptrdiff_t>(n, i + half + 1));
    j.end_exhale_level[static_cast<std::size_t>(i)] = percentile(window, kLowPercentile);
    high[static_cast<std::size_t>(i)] = percentile(window, kHighPercentile);
  }
  const std::vector<Cycle> cycles = find_cycles(truth, j.end_exhale_level, high, frame_rate_hz);
  for (const Cycle& c : cycles) j.cycle_starts.push_back(c.begin);
  follow_recent_exhale_ends(truth, cycles, frame_rate_hz, j.end_exhale_level);
  const auto count = static_cast<std::ptrdiff_t>(cycles.size());
  for (std::ptrdiff_t k = 0; k < count; ++k) {
    std::vector<double> periods, peaks;
    for (std::ptrdiff_t m = std::max<std::ptrdiff_t>(0, k - kNeighbourCycles);
         m <= std::min<std::ptrdiff_t>(count - 1, k + kNeighbourCycles); ++m) {
      periods.push_back(cycles[static_cast<std::size_t>(m)].period_s);
      peaks.push_back(cycles[static_cast<std::size_t>(m)].peak_mm);
    }
    const Cycle& c = cycles[static_cast<std::size_t>(k)];
    if (within(c.period_s, median(periods)) && within(c.peak_mm, median(peaks))) continue;
    for (std::size_t i = c.begin; i < c.end; ++i) j.regular[i] = false;
  }
  return j;
}

}  // namespace respgate::eval
