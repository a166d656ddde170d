#include "core/gating/breathing_cycles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/gating/recent_median.hpp"

namespace respgate {

double CycleDetector::median_period_s() const { return recent_median(periods_, count_); }
double CycleDetector::median_amplitude() const { return recent_median(amplitudes_, count_); }
double CycleDetector::median_exhale_end() const { return recent_median(exhale_ends_, count_); }

double CycleDetector::min_amplitude() const {
  return std::max(params_.min_amplitude, params_.noise_amplitude_sigmas * noise_.sigma());
}

double CycleDetector::hysteresis() const {
  const double amplitude = count_ > 0 ? median_amplitude() : 0.0;
  return std::max(params_.hysteresis_share * std::max(amplitude, min_amplitude()),
                  params_.noise_hysteresis_sigmas * noise_.sigma());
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
  rise_ns_ = previous_rise_ns_ = earlier_rise_ns_ = current_rise_ns_ = -1;
  history_.clear();
  noise_.restart();
}

// The last time, before the running maximum, that the signal rose through level: linear
// between the samples either side (the maximum's own time if the history does not reach back).
std::int64_t CycleDetector::rise_through_ns(double level) const {
  std::size_t k = 0;
  while (k < history_.size() && history_.newest(k).t_ns > extreme_ns_) ++k;
  for (; k + 1 < history_.size(); ++k) {
    const TimedSample& above = history_.newest(k);
    const TimedSample& below = history_.newest(k + 1);
    if (below.value < level && above.value >= level) {
      const double f = (level - below.value) / (above.value - below.value);
      return below.t_ns + static_cast<std::int64_t>(f * static_cast<double>(above.t_ns - below.t_ns));
    }
  }
  return extreme_ns_;
}

// The middle between the first and the last sample at or above level since the end of exhale
// (the running maximum's own time when the history does not reach back).
std::int64_t CycleDetector::plateau_middle_ns(double level) const {
  std::int64_t first_ns = -1, last_ns = -1;
  for (std::size_t k = 0; k < history_.size(); ++k) {
    const TimedSample& s = history_.newest(k);
    if (have_trough_ && s.t_ns <= trough_ns_) break;
    if (s.value < level) continue;
    if (last_ns < 0) last_ns = s.t_ns;
    first_ns = s.t_ns;
  }
  return first_ns < 0 ? extreme_ns_ : first_ns + (last_ns - first_ns) / 2;
}

// The first maximum, before any confirmed end of exhale: if the samples before it rose by a
// breath, their rise times the first cycle (so the first cycle completes at the second end
// of inhale, not the third).
void CycleDetector::time_first_rise() {
  double lowest = extreme_;
  for (std::size_t k = 0; k < history_.size(); ++k) lowest = std::min(lowest, history_.newest(k).value);
  if (extreme_ - lowest >= min_amplitude()) rise_ns_ = rise_through_ns(lowest + 0.5 * (extreme_ - lowest));
}

// The running maximum is an end of inhale (the signal fell the hysteresis below it at t_ns).
bool CycleDetector::confirm_inhale_end(double value, std::int64_t t_ns) {
  const double swing = have_trough_ ? extreme_ - trough_value_ : 0.0;
  const bool breath = have_trough_ && swing >= min_amplitude();
  bool completed = false;
  const std::int64_t middle_ns = plateau_middle_ns(extreme_ - 0.5 * hysteresis());
  if (breath) {
    const std::int64_t rise_ns = rise_through_ns(trough_value_ + 0.5 * swing);
    if (rise_ns_ >= 0) {
      const double period_s = static_cast<double>(rise_ns - rise_ns_) * 1e-9;
      if (period_s >= params_.min_period_s) {
        last_ = {middle_ns, rise_ns, extreme_, trough_value_, period_s, swing};
        periods_[count_ % kRecentCycles] = period_s;
        amplitudes_[count_ % kRecentCycles] = swing;
        exhale_ends_[count_ % kRecentCycles] = trough_value_;
        ++count_;
        completed = true;
      }
    }
    earlier_rise_ns_ = previous_rise_ns_;
    previous_rise_ns_ = rise_ns_;
    rise_ns_ = rise_ns;
  } else if (!have_trough_) {
    time_first_rise();
  }
  if (breath || !have_trough_) {
    peak_value_ = extreme_;
    peak_ns_ = middle_ns;
  }
  rising_ = false;
  current_rise_ns_ = -1;
  extreme_ = value;
  extreme_ns_ = t_ns;
  return completed;
}

// While a breath rises: the first crossing of its end of exhale plus half the median breath,
// linear between this sample and the one before.
void CycleDetector::time_current_rise(std::int64_t t_ns, double value) {
  if (current_rise_ns_ >= 0 || !have_trough_ || count_ == 0 || history_.size() < 2) return;
  const double level = trough_value_ + 0.5 * median_amplitude();
  if (value < level) return;
  const TimedSample& before = history_.newest(1);
  if (before.value >= level) {
    current_rise_ns_ = t_ns;
    return;
  }
  const double f = (level - before.value) / (value - before.value);
  current_rise_ns_ = before.t_ns + static_cast<std::int64_t>(f * static_cast<double>(t_ns - before.t_ns));
}

bool CycleDetector::update(std::int64_t t_ns, double value) {
  if (!std::isfinite(value)) {
    noise_.restart();
    return false;
  }
  history_.push(t_ns, value);
  noise_.add(value);
  if (!started_) {
    started_ = true;
    extreme_ = value;
    extreme_ns_ = t_ns;
    return false;
  }
  if (rising_) {
    time_current_rise(t_ns, value);
    if (value >= extreme_) {
      extreme_ = value;
      extreme_ns_ = t_ns;
      return false;
    }
    if (extreme_ - value < hysteresis()) return false;
    return confirm_inhale_end(value, t_ns);
  }
  if (value <= extreme_) {
    extreme_ = value;
    extreme_ns_ = t_ns;
    return false;
  }
  if (value - extreme_ < hysteresis()) return false;
  trough_value_ = extreme_;  // an end of exhale
  trough_ns_ = extreme_ns_;
  have_trough_ = true;
  rising_ = true;
  current_rise_ns_ = -1;
  time_current_rise(t_ns, value);
  extreme_ = value;
  extreme_ns_ = t_ns;
  return false;
}

}  // namespace respgate
