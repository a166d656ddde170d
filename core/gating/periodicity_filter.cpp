#include "core/gating/periodicity_filter.hpp"

#include <cmath>

namespace respgate {

bool PeriodicityFilter::recent_agree() const {
  const auto n = static_cast<std::size_t>(params_.required_regular_cycles);
  if (recent_count_ < n || n > kRecent || n == 0) return false;
  double period = 0.0, amplitude = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    period += recent_periods_[(recent_count_ - 1 - k) % kRecent];
    amplitude += recent_amplitudes_[(recent_count_ - 1 - k) % kRecent];
  }
  period /= static_cast<double>(n);
  amplitude /= static_cast<double>(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double p = recent_periods_[(recent_count_ - 1 - k) % kRecent];
    const double a = recent_amplitudes_[(recent_count_ - 1 - k) % kRecent];
    if (std::abs(p - period) > params_.max_period_deviation * period ||
        std::abs(a - amplitude) > params_.max_amplitude_deviation * amplitude)
      return false;
  }
  return true;
}

Regularity PeriodicityFilter::update(const CycleDetector& cycles, bool completed, std::int64_t t_ns, double value) {
  const bool have_reference = reference_count_ > 0;
  // The sample against the expected course of the cycle: outside the band of the last
  // extremes, or far from where the signal was one reference period ago (same phase of the
  // previous cycle).
  if (have_reference && std::isfinite(value)) {
    const double margin = params_.outlier_share * reference_amplitude_;
    bool outlier = value > cycles.last_inhale_end() + margin || value < cycles.last_exhale_end() - margin;
    // The previous cycle around the same phase: within +-10% of a period of t - T, so that
    // ordinary cycle-to-cycle variation of the period is not taken for a cough.
    const auto period_ns = static_cast<std::int64_t>(reference_period_s_ * 1e9);
    const std::int64_t from_ns = t_ns - period_ns - period_ns / 10, to_ns = t_ns - period_ns + period_ns / 10;
    double closest = -1.0;
    for (std::size_t k = 0; k < history_count_ && k < kHistory; ++k) {
      const Sample& s = history_[(history_count_ - 1 - k) % kHistory];
      if (s.t_ns > to_ns) continue;
      if (s.t_ns < from_ns) break;
      const double d = std::abs(value - s.value);
      if (closest < 0.0 || d < closest) closest = d;
    }
    outlier = outlier || closest > margin;
    if (outlier) {
      irregular_ = true;
      regular_in_a_row_ = 0;
    }
  }
  if (std::isfinite(value)) history_[history_count_++ % kHistory] = Sample{t_ns, value};
  // Overdue end of inhale.
  if (have_reference && cycles.last_inhale_end_ns() >= 0 &&
      static_cast<double>(t_ns - cycles.last_inhale_end_ns()) * 1e-9 >
          params_.max_period_factor * reference_period_s_) {
    irregular_ = true;
    regular_in_a_row_ = 0;
  }
  if (completed) {
    const BreathingCycle& c = cycles.last_cycle();
    bool regular = true;
    if (have_reference) {
      regular = std::abs(c.period_s - reference_period_s_) <= params_.max_period_deviation * reference_period_s_ &&
                std::abs(c.amplitude - reference_amplitude_) <= params_.max_amplitude_deviation * reference_amplitude_;
    }
    if (regular) {
      recent_count_ = 0;  // the run of odd cycles, if any, is over
      ++regular_in_a_row_;
      // The reference follows the regular cycles only, so a run of odd cycles cannot drag it.
      reference_period_s_ = have_reference ? 0.7 * reference_period_s_ + 0.3 * c.period_s : c.period_s;
      reference_amplitude_ = have_reference ? 0.7 * reference_amplitude_ + 0.3 * c.amplitude : c.amplitude;
      ++reference_count_;
    } else {
      recent_periods_[recent_count_ % kRecent] = c.period_s;
      recent_amplitudes_[recent_count_ % kRecent] = c.amplitude;
      ++recent_count_;
      if (recent_agree()) {
        // A new regular pattern: it becomes the reference, and it has already lasted long enough.
        reference_period_s_ = c.period_s;
        reference_amplitude_ = c.amplitude;
        regular_in_a_row_ = params_.required_regular_cycles;
        recent_count_ = 0;
      } else {
        regular_in_a_row_ = 0;
        irregular_ = true;
      }
    }
    if (regular_in_a_row_ >= params_.required_regular_cycles) {
      irregular_ = false;
      ever_regular_ = true;
    }
  }
  if (irregular_) return Regularity::kIrregular;
  return ever_regular_ ? Regularity::kRegular : Regularity::kLearning;
}

}  // namespace respgate
