// The cycle detector and the periodicity filter on the breathing that a fixed-threshold filter
// failed: shallow breathing close to the surrogate's noise, and cycles that dwell at end of
// inhale instead of end of exhale, both with the cycle-to-cycle variation of real breathing.
// Their thresholds follow the measured noise and their timing the rise of each breath.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "core/gating/breathing_cycles.hpp"
#include "core/gating/noise_estimate.hpp"
#include "core/gating/periodicity_filter.hpp"

using namespace respgate;

namespace {
constexpr double kRateHz = 20.0;
std::int64_t t_of(int k) { return static_cast<std::int64_t>(k * 1e9 / kRateHz); }

enum class Dwell { kEndExhale, kEndInhale };

// One cycle's rise above its end of exhale at phase u in [0, 1), 0 = end of inhale.
double cycle_rise(double u, Dwell dwell) {
  const double c = std::cos(M_PI * u);
  const double c4 = c * c * c * c;  // peaked at u = 0, long and flat around u = 0.5
  return dwell == Dwell::kEndExhale ? c4 : 1.0 - std::pow(std::sin(M_PI * u), 4.0);
}

// Breathing whose period and amplitude vary by `variation` (standard deviation, share) from
// cycle to cycle, plus white Gaussian noise; one value per frame.
struct BreathingTrace {
  std::vector<double> values;
  std::vector<double> periods_s;  // of the cycles, in order
};

BreathingTrace breathing(double seconds, double period_s, double amplitude, Dwell dwell, double variation,
                         double noise_sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  BreathingTrace trace;
  double cycle_start_s = 0.0, cycle_period_s = period_s, cycle_amplitude = amplitude;
  trace.periods_s.push_back(cycle_period_s);
  for (int k = 0; k < static_cast<int>(seconds * kRateHz); ++k) {
    const double t_s = k / kRateHz;
    while (t_s >= cycle_start_s + cycle_period_s) {
      cycle_start_s += cycle_period_s;
      cycle_period_s = period_s * (1.0 + variation * gauss(rng));
      cycle_amplitude = amplitude * (1.0 + variation * gauss(rng));
      trace.periods_s.push_back(cycle_period_s);
    }
    const double u = (t_s - cycle_start_s) / cycle_period_s;
    trace.values.push_back(cycle_amplitude * cycle_rise(u, dwell) + noise_sigma * gauss(rng));
  }
  return trace;
}

struct Verdicts {
  int completed = 0;
  double irregular_share_after_learning = 0.0;
  IrregularCause first_cause = IrregularCause::kNone;
  std::vector<double> periods_s;
};

Verdicts run(const std::vector<double>& values) {
  CycleDetector d;
  PeriodicityFilter f;
  Verdicts v;
  int irregular = 0, after_learning = 0;
  for (int k = 0; k < static_cast<int>(values.size()); ++k) {
    const bool c = d.update(t_of(k), values[static_cast<std::size_t>(k)]);
    const Regularity r = f.update(d, c, t_of(k), values[static_cast<std::size_t>(k)]);
    if (c) {
      ++v.completed;
      v.periods_s.push_back(d.last_cycle().period_s);
    }
    if (r == Regularity::kLearning) continue;
    ++after_learning;
    if (r == Regularity::kIrregular) {
      ++irregular;
      if (v.first_cause == IrregularCause::kNone) v.first_cause = f.last_irregular_cause();
    }
  }
  v.irregular_share_after_learning = after_learning > 0 ? static_cast<double>(irregular) / after_learning : 1.0;
  return v;
}
}  // namespace

TEST_CASE("noise estimate: the standard deviation of white noise on top of breathing") {
  for (const double sigma : {0.02, 0.05, 0.2}) {
    const BreathingTrace b = breathing(120.0, 4.0, 10.0, Dwell::kEndExhale, 0.0, sigma, 5);
    NoiseEstimate noise;
    for (const double x : b.values) noise.add(x);
    INFO("sigma " << sigma << ": estimated " << noise.sigma());
    // Breathing's curvature adds a little (10 mm in 4 s: about 0.006 mm), never takes away.
    CHECK(noise.sigma() > 0.9 * sigma);
    CHECK(noise.sigma() < 1.35 * sigma);
  }
}

TEST_CASE("cycles: a shallow breath a few times its noise is seen, with its period and amplitude") {
  // 1 mm breathing, noise 0.05 mm: the old fixed 1 mm minimum swing missed it altogether.
  const BreathingTrace b = breathing(120.0, 5.0, 1.0, Dwell::kEndExhale, 0.0, 0.05, 7);
  CycleDetector d;
  int completed = 0;
  for (int k = 0; k < static_cast<int>(b.values.size()); ++k)
    completed += d.update(t_of(k), b.values[static_cast<std::size_t>(k)]) ? 1 : 0;
  CHECK(completed >= 21);
  CHECK(completed <= 24);
  CHECK(d.median_period_s() == Approx(5.0).margin(0.1));
  CHECK(d.median_amplitude() == Approx(1.0).margin(0.2));
}

TEST_CASE("cycles: a breath that dwells at end of inhale is timed on its rise, not on its plateau") {
  const BreathingTrace b = breathing(120.0, 5.0, 10.0, Dwell::kEndInhale, 0.0, 0.1, 11);
  const Verdicts v = run(b.values);
  REQUIRE(v.periods_s.size() >= 20);
  double worst = 0.0;
  for (const double p : v.periods_s) worst = std::max(worst, std::abs(p - 5.0));
  INFO("worst period error " << worst << " s over " << v.periods_s.size() << " cycles");
  CHECK(worst < 0.1);  // the maximum of the noisy plateau wanders by a second and more
}

TEST_CASE("periodicity: regular breathing stays regular, shallow or not, whichever end it dwells at") {
  // 8 % cycle-to-cycle variation of period and amplitude, as real regular breathing has.
  struct Case {
    double amplitude, noise_sigma, period_s;
    Dwell dwell;
  };
  for (const Case c : {Case{1.1, 0.04, 5.0, Dwell::kEndExhale}, Case{1.1, 0.04, 5.0, Dwell::kEndInhale},
                       Case{10.0, 0.1, 4.0, Dwell::kEndInhale}, Case{10.0, 0.1, 10.0, Dwell::kEndInhale},
                       Case{3.0, 0.05, 2.4, Dwell::kEndExhale}}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const BreathingTrace b = breathing(180.0, c.period_s, c.amplitude, c.dwell, 0.08, c.noise_sigma, seed);
      const Verdicts v = run(b.values);
      INFO("amplitude " << c.amplitude << ", noise " << c.noise_sigma << ", period " << c.period_s << " s, dwell "
                        << (c.dwell == Dwell::kEndExhale ? "end-exhale" : "end-inhale") << ", seed " << seed
                        << ": irregular " << 100 * v.irregular_share_after_learning << " % after learning, first "
                        << irregular_cause_name(v.first_cause));
      CHECK(v.irregular_share_after_learning < 0.15);
    }
  }
}
