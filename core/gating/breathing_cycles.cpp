#include "core/gating/breathing_cycles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace respgate {

namespace {
template <std::size_t N>
double median_of(const std::array<double, N>& values, std::size_t count) {
  const std::size_t n = std::min(count, N);
  if (n == 0) return 0.0;
  std::array<double, N> sorted = values;
  std::sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n));
  return n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
}
}  // namespace

double CycleDetector::median_period_s() const { return median_of(periods_, count_); }
double CycleDetector::median_amplitude() const { return median_of(amplitudes_, count_); }
double CycleDetector::median_exhale_end() const { return median_of(exhale_ends_, count_); }

double CycleDetector::hysteresis() const {
  const double amplitude = count_ > 0 ? median_amplitude() : params_.min_amplitude;
  return params_.hysteresis_share * std::max(amplitude, params_.min_amplitude);
}

double CycleDetector::rate_bpm() const {
  const double p = median_period_s();
  return p > 0.0 ? 60.0 / p : 0.0;
}

double CycleDetector::phase(std::int64_t t_ns) const {
  const double period = median_period_s();
  if (peak_ns_ < 0 || !(period > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double p = static_cast<double>(t_ns - peak_ns_) * 1e-9 / period;
  return std::clamp(p, 0.0, 0.999);
}

void CycleDetector::restart() {
  started_ = false;
  rising_ = false;
  peak_ns_ = -1;
  have_trough_ = false;
}

bool CycleDetector::update(std::int64_t t_ns, double value) {
  if (!std::isfinite(value)) return false;
  if (!started_) {
    started_ = true;
    extreme_ = value;
    extreme_ns_ = t_ns;
    return false;
  }
  if (rising_) {
    if (value >= extreme_) {
      extreme_ = value;
      extreme_ns_ = t_ns;
      return false;
    }
    if (extreme_ - value < hysteresis()) return false;
    // An end of inhale at extreme_ns_.
    const double swing = have_trough_ ? extreme_ - trough_value_ : 0.0;
    const bool breath = have_trough_ && swing >= params_.min_amplitude;
    bool completed = false;
    if (breath && peak_ns_ >= 0) {
      const double period_s = static_cast<double>(extreme_ns_ - peak_ns_) * 1e-9;
      if (period_s >= params_.min_period_s) {
        last_ = {extreme_ns_, extreme_, trough_value_, period_s, swing};
        periods_[count_ % kHistory] = period_s;
        amplitudes_[count_ % kHistory] = swing;
        exhale_ends_[count_ % kHistory] = trough_value_;
        ++count_;
        completed = true;
      }
    }
    if (breath || !have_trough_) {
      peak_value_ = extreme_;
      peak_ns_ = extreme_ns_;
    }
    rising_ = false;
    extreme_ = value;
    extreme_ns_ = t_ns;
    return completed;
  }
  if (value <= extreme_) {
    extreme_ = value;
    extreme_ns_ = t_ns;
    return false;
  }
  if (value - extreme_ < hysteresis()) return false;
  trough_value_ = extreme_;  // an end of exhale
  have_trough_ = true;
  rising_ = true;
  extreme_ = value;
  extreme_ns_ = t_ns;
  return false;
}

}  // namespace respgate
