#include "core/breathing_rate.hpp"

#include <algorithm>
#include <cmath>

namespace respgate {

void BreathingRateEstimator::reset() { *this = BreathingRateEstimator(hysteresis_, tau_s_); }

void BreathingRateEstimator::update(std::int64_t t_ns, double value) {
  if (!std::isfinite(value)) return;
  if (!have_mean_) {
    mean_ = value;
    have_mean_ = true;
    last_t_ns_ = t_ns;
    return;
  }
  const double dt_s = static_cast<double>(t_ns - last_t_ns_) * 1e-9;
  last_t_ns_ = t_ns;
  const double alpha = dt_s > 0.0 ? 1.0 - std::exp(-dt_s / tau_s_) : 0.0;
  mean_ += alpha * (value - mean_);
  const double x = value - mean_;
  mean_square_ += alpha * (x * x - mean_square_);
  const double hysteresis = std::max(hysteresis_, 0.5 * std::sqrt(mean_square_));
  if (below_ && x > hysteresis) {
    below_ = false;
    if (last_crossing_ns_ >= 0) {
      const double period_s = static_cast<double>(t_ns - last_crossing_ns_) * 1e-9;
      periods_s_[period_count_ % kPeriods] = period_s;
      ++period_count_;
    }
    last_crossing_ns_ = t_ns;
  } else if (!below_ && x < -hysteresis) {
    below_ = true;
  }
}

double BreathingRateEstimator::rate_bpm() const {
  const std::size_t n = std::min(period_count_, kPeriods);
  if (n < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += periods_s_[i];
  return 60.0 * static_cast<double>(n) / sum;
}

}  // namespace respgate
