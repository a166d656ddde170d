#include "drivers/sim/synthetic_breathing.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "drivers/sim/sim_random.hpp"

namespace respgate {
namespace {

constexpr double kClipSigma = 2.5;

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("SyntheticBreathing: ") + what);
}

double shape(BreathingDwell dwell, int n, double phase) {
  if (dwell == BreathingDwell::kEndExhale) return std::pow(std::cos(std::numbers::pi * phase), 2 * n);
  return 1.0 - std::pow(std::sin(std::numbers::pi * phase), 2 * n);
}

}  // namespace

BreathingWaveform synthetic_waveform(const SyntheticBreathing& p) {
  require(p.amplitude_mm >= 0.0 && p.amplitude_mm <= 50.0, "amplitude_mm must be in 0 .. 50");
  require(p.rate_bpm >= 1.0 && p.rate_bpm <= 60.0, "rate_bpm must be in 1 .. 60");
  require(p.shape_n >= 1 && p.shape_n <= 6, "shape_n must be in 1 .. 6");
  require(p.variation >= 0.0 && p.variation <= 0.3, "variation must be in 0 .. 0.3");
  require(p.duration_s > 0.0 && p.duration_s <= 3600.0, "duration_s must be in (0, 3600]");
  require(p.sample_period_s >= 1e-3 && p.sample_period_s <= 0.1, "sample_period_s must be in 0.001 .. 0.1");
  std::mt19937_64 rng(sim::splitmix64(p.seed ^ 0x73796e7468ULL));
  const auto draw = [&] {
    return 1.0 + p.variation * std::clamp(sim::normal_pair(rng).first, -kClipSigma, kClipSigma);
  };
  const double nominal_period_s = 60.0 / p.rate_bpm;
  double cycle_start_s = 0.0;
  double period_s = nominal_period_s * draw();
  double crest_now = draw(), crest_next = draw();

  BreathingWaveform w;
  w.sample_period_s = p.sample_period_s;
  const auto n = static_cast<std::size_t>(std::floor(p.duration_s / p.sample_period_s + 1e-9)) + 1;
  w.rise.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t_s = static_cast<double>(k) * p.sample_period_s;
    while (t_s >= cycle_start_s + period_s) {
      cycle_start_s += period_s;
      period_s = nominal_period_s * draw();
      crest_now = crest_next;
      crest_next = draw();
    }
    const double phase = (t_s - cycle_start_s) / period_s;
    const double blend = 0.5 * (1.0 - std::cos(std::numbers::pi * phase));
    const double crest = crest_now + (crest_next - crest_now) * blend;
    w.rise.push_back(p.amplitude_mm * crest * shape(p.dwell, p.shape_n, phase));
  }
  return w;
}

}  // namespace respgate
