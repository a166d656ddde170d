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
    case IrregularCause::kTooSteep: return "too_steep";
  }
  return "unknown";
}

void PeriodicityFilter::mark_irregular(IrregularCause cause, int cycles_to_release) {
  // A hold already under way keeps its longer release.
  cycles_to_release_ = irregular_ ? std::max(cycles_to_release_, cycles_to_release) : cycles_to_release;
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

namespace {

// The distance from value to the closest sample within tolerance_ns of same_phase_ns (-1: none).
double closest_at(const SampleHistory& history, std::int64_t same_phase_ns, std::int64_t tolerance_ns, double value) {
  const std::int64_t from_ns = same_phase_ns - tolerance_ns, to_ns = same_phase_ns + tolerance_ns;
  double closest = -1.0;
  for (std::size_t k = 1; k < history.size(); ++k) {  // 0 is this sample
    const TimedSample& s = history.newest(k);
    if (s.t_ns > to_ns) continue;
    if (s.t_ns < from_ns) break;
    const double d = std::abs(value - s.value);
    if (closest < 0.0 || d < closest) closest = d;
  }
  return closest;
}

// The value span_ns before the newest sample (linear between the samples either side); NaN
// when the history does not reach back so far.
double value_before(const SampleHistory& history, std::int64_t span_ns) {
  if (history.size() < 2) return std::nan("");
  const std::int64_t at_ns = history.newest(0).t_ns - span_ns;
  for (std::size_t k = 1; k < history.size(); ++k) {
    const TimedSample& s = history.newest(k);
    if (s.t_ns > at_ns) continue;
    const TimedSample& after = history.newest(k - 1);
    const double f = static_cast<double>(at_ns - s.t_ns) / static_cast<double>(after.t_ns - s.t_ns);
    return s.value + f * (after.value - s.value);
  }
  return std::nan("");
}

// The largest change over span_ns between samples from from_ns to to_ns (0: none).
double steepest_move(const SampleHistory& history, std::int64_t from_ns, std::int64_t to_ns, std::int64_t span_ns) {
  double steepest = 0.0;
  std::size_t j = 1;  // the first sample at least span_ns older than sample k
  for (std::size_t k = 0; k < history.size(); ++k) {
    const TimedSample& a = history.newest(k);
    if (a.t_ns > to_ns) continue;
    if (a.t_ns - span_ns < from_ns) break;
    j = std::max(j, k + 1);
    while (j < history.size() && history.newest(j).t_ns > a.t_ns - span_ns) ++j;
    if (j >= history.size()) break;
    steepest = std::max(steepest, std::abs(a.value - history.newest(j).value));
  }
  return steepest;
}

}  // namespace

// Did the signal move farther over the last steep_span_s than any reference breath does?
bool PeriodicityFilter::too_steep(const CycleDetector& cycles, std::int64_t t_ns, double value) const {
  if (!(reference_steepest_ > 0.0)) return false;
  const auto span_ns = static_cast<std::int64_t>(params_.steep_span_s * 1e9);
  const SampleHistory& history = cycles.history();
  if (history.size() == 0 || history.newest(0).t_ns != t_ns) return false;
  const double before = value_before(history, span_ns);
  if (!std::isfinite(before)) return false;
  // Two noisy samples differ by sqrt(2) of the noise.
  const double limit = std::max(params_.steepness_factor * reference_steepest_,
                                params_.noise_outlier_sigmas * std::sqrt(2.0) * cycles.noise_sigma());
  return std::abs(value - before) > limit;
}

// Is the sample farther than margin from every sample of the last two cycles around the same
// phase? The same phase: as long after an earlier breath's rise as this sample is after its
// own breath's (one reference period back while the rises are not known yet). Its own breath
// is the one rising now once it has risen through its middle, else the last one. Two cycles,
// not one: a single odd cycle (a breath a little early or deep, which the cycle check judges)
// must not make the next, ordinary one look off course.
bool PeriodicityFilter::off_course(const CycleDetector& cycles, std::int64_t t_ns, double value, double margin) const {
  const auto period_ns = static_cast<double>(reference_period_s_ * 1e9);
  std::int64_t own_rise_ns = -1, back_1_ns = -1, back_2_ns = -1;
  if (cycles.current_rise_ns() >= 0) {
    own_rise_ns = cycles.current_rise_ns();
    back_1_ns = cycles.last_rise_ns();
    back_2_ns = cycles.previous_rise_ns();
  } else {
    own_rise_ns = cycles.last_rise_ns();
    back_1_ns = cycles.previous_rise_ns();
    back_2_ns = cycles.earlier_rise_ns();
  }
  const SampleHistory& history = cycles.history();
  if (own_rise_ns < 0 || back_1_ns < 0) {
    const auto tolerance_ns = static_cast<std::int64_t>(params_.phase_tolerance * period_ns);
    return closest_at(history, t_ns - static_cast<std::int64_t>(period_ns), tolerance_ns, value) > margin;
  }
  const std::int64_t since_rise_ns = t_ns - own_rise_ns;
  const auto tolerance_ns = static_cast<std::int64_t>(params_.phase_tolerance * period_ns +
                                                      params_.phase_drift * static_cast<double>(since_rise_ns));
  const double one_back = closest_at(history, back_1_ns + since_rise_ns, tolerance_ns, value);
  if (one_back <= margin) return false;
  if (back_2_ns < 0) return true;
  const double two_back = closest_at(history, back_2_ns + since_rise_ns, tolerance_ns, value);
  return two_back < 0.0 || two_back > margin;
}

bool PeriodicityFilter::regular_cycle(const BreathingCycle& c, double noise_sigma) const {
  const double amplitude_tolerance =
      std::max(params_.max_amplitude_deviation * reference_amplitude_, params_.noise_deviation_sigmas * noise_sigma);
  return std::abs(c.period_s - reference_period_s_) <= params_.max_period_deviation * reference_period_s_ &&
         std::abs(c.amplitude - reference_amplitude_) <= amplitude_tolerance;
}

// The steepest move of the cycle just completed: from the previous breath's rise to the end
// of inhale that completed it.
double PeriodicityFilter::cycle_steepest_move(const CycleDetector& cycles) const {
  const BreathingCycle& c = cycles.last_cycle();
  const auto span_ns = static_cast<std::int64_t>(params_.steep_span_s * 1e9);
  const auto from_ns = c.rise_ns - static_cast<std::int64_t>(c.period_s * 1e9);
  return steepest_move(cycles.history(), from_ns, cycles.history().newest(0).t_ns, span_ns);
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
    const double steepest = cycle_steepest_move(cycles);
    reference_steepest_ = have_reference ? 0.7 * reference_steepest_ + 0.3 * steepest : steepest;
    ++reference_count_;
  } else {
    recent_periods_[recent_count_ % kRecent] = c.period_s;
    recent_amplitudes_[recent_count_ % kRecent] = c.amplitude;
    ++recent_count_;
    if (recent_agree(cycles.noise_sigma())) {
      // A new regular pattern: it becomes the reference, and it has already lasted long enough.
      reference_period_s_ = c.period_s;
      reference_amplitude_ = c.amplitude;
      reference_steepest_ = cycle_steepest_move(cycles);
      regular_in_a_row_ = params_.required_regular_cycles;
      recent_count_ = 0;
    } else {
      const bool odd_period =
          std::abs(c.period_s - reference_period_s_) > params_.max_period_deviation * reference_period_s_;
      mark_irregular(odd_period ? IrregularCause::kOddPeriod : IrregularCause::kOddAmplitude,
                     recent_count_ == 1 ? params_.cycles_after_odd_cycle : params_.required_regular_cycles);
    }
  }
  if (regular_in_a_row_ >= (ever_regular_ ? cycles_to_release_ : params_.required_regular_cycles)) {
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
      mark_irregular(IrregularCause::kBeyondExtremes, params_.required_regular_cycles);
    else if (too_steep(cycles, t_ns, value))
      mark_irregular(IrregularCause::kTooSteep, params_.required_regular_cycles);
    else if (off_course(cycles, t_ns, value, margin))
      mark_irregular(IrregularCause::kOffCourse, params_.required_regular_cycles);
  }
  if (have_reference && cycles.last_inhale_end_ns() >= 0 &&
      static_cast<double>(t_ns - cycles.last_inhale_end_ns()) * 1e-9 > params_.max_period_factor * reference_period_s_)
    mark_irregular(IrregularCause::kOverdue, params_.required_regular_cycles);
  if (completed) judge_cycle(cycles);
  if (irregular_) return Regularity::kIrregular;
  return ever_regular_ ? Regularity::kRegular : Regularity::kLearning;
}

}  // namespace respgate
