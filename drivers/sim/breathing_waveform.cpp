#include "drivers/sim/breathing_waveform.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace respgate {

double BreathingWaveform::at(double t_s) const {
  if (rise.empty()) return 0.0;
  const double x = t_s / sample_period_s;
  if (!(x > 0.0)) return rise.front();
  const auto i = static_cast<std::size_t>(x);
  if (i + 1 >= rise.size()) return rise.back();
  const double w = x - static_cast<double>(i);
  return rise[i] + w * (rise[i + 1] - rise[i]);
}

double BreathingWaveform::max_rise() const { return rise.empty() ? 0.0 : *std::max_element(rise.begin(), rise.end()); }

double BreathingWaveform::duration_s() const {
  return rise.empty() ? 0.0 : sample_period_s * static_cast<double>(rise.size() - 1);
}

std::string BreathingWaveform::problem() const {
  if (!(sample_period_s > 0.0) || !std::isfinite(sample_period_s)) return "waveform: sample_period_s must be > 0";
  if (rise.empty()) return "waveform: no samples";
  for (const double r : rise)
    if (!std::isfinite(r) || r < 0.0) return "waveform: every rise must be finite and >= 0";
  return {};
}

BreathingWaveform resample_waveform(const std::vector<double>& t_s, const std::vector<double>& value, double period_s) {
  if (!(period_s > 0.0)) throw std::invalid_argument("resample_waveform: period must be > 0");
  if (t_s.size() != value.size()) throw std::invalid_argument("resample_waveform: times and values differ in length");
  if (t_s.size() < 2) throw std::invalid_argument("resample_waveform: fewer than two samples");
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (!std::isfinite(t_s[i]) || !std::isfinite(value[i]))
      throw std::invalid_argument("resample_waveform: non-finite sample " + std::to_string(i));
    if (i > 0 && !(t_s[i] > t_s[i - 1]))
      throw std::invalid_argument("resample_waveform: times do not increase at sample " + std::to_string(i));
  }
  BreathingWaveform w;
  w.sample_period_s = period_s;
  const double span_s = t_s.back() - t_s.front();
  const auto n = static_cast<std::size_t>(std::floor(span_s / period_s + 1e-9)) + 1;
  w.rise.reserve(n);
  std::size_t j = 1;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = t_s.front() + static_cast<double>(k) * period_s;
    while (j + 1 < t_s.size() && t_s[j] < t) ++j;
    const double a = std::clamp((t - t_s[j - 1]) / (t_s[j] - t_s[j - 1]), 0.0, 1.0);
    w.rise.push_back(value[j - 1] + a * (value[j] - value[j - 1]));
  }
  const double low = *std::min_element(w.rise.begin(), w.rise.end());
  for (double& r : w.rise) r -= low;
  return w;
}

}  // namespace respgate
