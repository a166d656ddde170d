#include "core/gating/periodicity_filter.hpp"

#include <algorithm>
#include <cmath>

namespace respgate {

const char* irregular_cause_name(IrregularCause cause) {
  switch (cause) {
    case IrregularCause::kNone: return "none";
    case IrregularCause::kBeyondExtremes: return "beyond_extremes";
    case IrregularCause::kOffCourse: return "off_course";
    case IrregularCause::kOverdue: return "overdue";
    case IrregularCause::kOddPeriod: return "odd_period";
    case IrregularCause::kOddAmplitude: return "odd_amplitude";
  }
  return "unknown";
}

void PeriodicityFilter::mark_irregular(IrregularCause cause) {
  irregular_ = true;
  regular_in_a_row_ = 0;
  cause_ = cause;
}

bool PeriodicityFilter::recent_agree(double noise_sigma) const {
  const auto n = static_cast<std::size_t>(params_.required_regular_cycles);
  if (recent_count_ < n || n > kRecent || n == 0) return false;
  double period = 0.0, amplitude = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    period += recent_periods_[(recent_count_ - 1 - k) % kRecent];
    amplitude += recent_amplitudes_[(recent_count_ - 1 - k) % kRecent];
  }
  period /= static_cast<double>(n);
  amplitude /= static_cast<double>(n);
  const double amplitude_tolerance =
      std::max(params_.max_amplitude_deviation * amplitude, params_.noise_deviation_sigmas * noise_sigma);
  for (std::size_t k = 0; k < n; ++k) {
    const double p = recent_periods_[(recent_count_ - 1 - k) % kRecent];
    const double a = recent_amplitudes_[(recent_count_ - 1 - k) % kRecent];
    if (std::abs(p - period) > params_.max_period_deviation * period || std::abs(a - amplitude) > amplitude_tolerance)
      return false;
  }
  return true;
}

bool PeriodicityFilter::beyond_extremes(const CycleDetector& cycles, double value, double margin) const {
  return value > cycles.last_inhale_end() + margin || value < cycles.last_exhale_end() - margin;
}

// Is the sample farther than margin from every sample of the previous cycle around the same
// phase? The same phase: as long after the previous rise as this sample is after the last one
// (one reference period back while the rises are not known yet).
bool PeriodicityFilter::off_course(const CycleDetector& cycles, std::int64_t t_ns, double value, double margin) const {
  const auto period_ns = static_cast<double>(reference_period_s_ * 1e9);
  std::int64_t same_phase_ns = t_ns - static_cast<std::int64_t>(period_ns), since_rise_ns = 0;
  if (cycles.previous_rise_ns() >= 0) {
    since_rise_ns = t_ns - cycles.last_rise_ns();
    same_phase_ns = cycles.previous_rise_ns() + since_rise_ns;
  }
  const auto tolerance_ns = static_cast<std::int64_t>(params_.phase_tolerance * period_ns +
                                                      params_.phase_drift * static_cast<double>(since_rise_ns));
  const std::int64_t from_ns = same_phase_ns - tolerance_ns, to_ns = same_phase_ns + tolerance_ns;
  const SampleHistory& history = cycles.history();
  double closest = -1.0;
  for (std::size_t k = 1; k < history.size(); ++k) {  // 0 is this sample
    const TimedSample& s = history.newest(k);
    if (s.t_ns > to_ns) continue;
    if (s.t_ns < from_ns) break;
    const double d = std::abs(value - s.value);
    if (closest < 0.0 || d < closest) closest = d;
  }
  return closest > margin;
}

bool PeriodicityFilter::regular_cycle(const BreathingCycle& c, double noise_sigma) const {
  const double amplitude_tolerance =
      std::max(params_.max_amplitude_deviation * reference_amplitude_, params_.noise_deviation_sigmas * noise_sigma);
  return std::abs(c.period_s - reference_period_s_) <= params_.max_period_deviation * reference_period_s_ &&
         std::abs(c.amplitude - reference_amplitude_) <= amplitude_tolerance;
}

// A completed cycle: regular ones move the reference; a run of odd ones that agree with each
// other becomes the new reference.
void PeriodicityFilter::judge_cycle(const CycleDetector& cycles) {
  const BreathingCycle& c = cycles.last_cycle();
  const bool have_reference = reference_count_ > 0;
  if (!have_reference || regular_cycle(c, cycles.noise_sigma())) {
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
    if (recent_agree(cycles.noise_sigma())) {
      // A new regular pattern: it becomes the reference, and it has already lasted long enough.
      reference_period_s_ = c.period_s;
      reference_amplitude_ = c.amplitude;
      regular_in_a_row_ = params_.required_regular_cycles;
      recent_count_ = 0;
    } else {
      const bool odd_period =
          std::abs(c.period_s - reference_period_s_) > params_.max_period_deviation * reference_period_s_;
      mark_irregular(odd_period ? IrregularCause::kOddPeriod : IrregularCause::kOddAmplitude);
    }
  }
  if (regular_in_a_row_ >= params_.required_regular_cycles) {
    irregular_ = false;
    ever_regular_ = true;
  }
}

Regularity PeriodicityFilter::update(const CycleDetector& cycles, bool completed, std::int64_t t_ns, double value) {
  const bool have_reference = reference_count_ > 0;
  if (have_reference && std::isfinite(value)) {
    const double margin =
        std::max(params_.outlier_share * reference_amplitude_, params_.noise_outlier_sigmas * cycles.noise_sigma());
    if (beyond_extremes(cycles, value, margin))
      mark_irregular(IrregularCause::kBeyondExtremes);
    else if (off_course(cycles, t_ns, value, margin))
      mark_irregular(IrregularCause::kOffCourse);
  }
  if (have_reference && cycles.last_inhale_end_ns() >= 0 &&
      static_cast<double>(t_ns - cycles.last_inhale_end_ns()) * 1e-9 > params_.max_period_factor * reference_period_s_)
    mark_irregular(IrregularCause::kOverdue);
  if (completed) judge_cycle(cycles);
  if (irregular_) return Regularity::kIrregular;
  return ever_regular_ ? Regularity::kRegular : Regularity::kLearning;
}

}  // namespace respgate
