#include "core/gating/gate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/gating/recent_median.hpp"

namespace respgate {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

void Gate::reset() {
  BreathHoldGate breath_hold = breath_hold_;  // a pending reference request outlives a reset
  *this = Gate(config_);
  breath_hold_ = breath_hold;
  breath_hold_.reset();
}

void Gate::reset_baseline() { have_reference_ = false; }

void Gate::requalify() {
  requalifying_ = true;
  cycles_.restart();
  predictor_.reset();  // its samples end before the stall
  inside_ = false;
  breath_hold_.resettle();
}

// Parameter setters.
bool Gate::set_amplitude_window(double lower, double upper) {
  if (!std::isfinite(lower) || !std::isfinite(upper) || !(lower < upper)) return false;
  config_.window_lower = lower;
  config_.window_upper = upper;
  config_.mode = GateMode::kAmplitude;
  inside_ = false;
  return true;
}

bool Gate::set_phase_window(double lower, double upper) {
  const auto unit = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  if (!unit(lower) || !unit(upper) || lower == upper) return false;
  config_.phase_lower = lower;
  config_.phase_upper = upper;
  config_.mode = GateMode::kPhase;
  return true;
}

bool Gate::set_surrogate(int region_index, GatingQuantity quantity) {
  if (region_index < 0) return false;
  config_.region_index = region_index;
  config_.quantity = quantity;
  reset();
  return true;
}

// An irregular episode ends the run; each cycle completed outside one joins it.
void Gate::follow_baseline(bool completed, Regularity regularity) {
  if (regularity == Regularity::kIrregular) {
    run_cycles_ = 0;
    return;
  }
  if (!completed) return;
  run_exhale_ends_[run_cycles_ % run_exhale_ends_.size()] = cycles_.last_cycle().exhale_end_value;
  ++run_cycles_;
}

double Gate::baseline() const {
  return run_cycles_ == 0 ? cycles_.median_exhale_end() : recent_median(run_exhale_ends_, run_cycles_);
}

bool Gate::in_window(double relative, double amplitude) {
  double lower = config_.window_lower, upper = config_.window_upper, h = config_.hysteresis;
  if (config_.window_unit == WindowUnit::kPercentOfAmplitude) {
    lower *= amplitude / 100.0;
    upper *= amplitude / 100.0;
    h *= amplitude / 100.0;
  }
  // Entering needs the inner window, staying the outer one.
  inside_ =
      inside_ ? (relative >= lower - h && relative <= upper + h) : (relative >= lower + h && relative <= upper - h);
  return inside_;
}

bool Gate::in_phase_window(double phase) const {
  if (!std::isfinite(phase)) return false;
  return config_.phase_lower <= config_.phase_upper ? (phase >= config_.phase_lower && phase <= config_.phase_upper)
                                                    : (phase >= config_.phase_lower || phase <= config_.phase_upper);
}

GateOutput Gate::update(const GateInput& in) {
  GateOutput out;
  out.hold_reasons = in.upstream;
  if (!in.armed) out.hold_reasons |= kHoldNotArmed;
  if (requalifying_) out.hold_reasons |= kHoldRequalifying;
  const bool usable = std::isfinite(in.signal) && in.region_points >= config_.min_region_points &&
                      (in.upstream & (kHoldNoFreshFrame | kHoldCameraFault | kHoldNoCouch | kHoldNoPatient)) == 0;
  if (config_.mode == GateMode::kBreathHold) {
    update_breath_hold(in, usable, out);
    return out;
  }
  if (!usable) {
    out.hold_reasons |= kHoldLowQuality | kHoldOutOfWindow;
    if (state_ != State::kTracking) out.hold_reasons |= kHoldLearning;
    if (state_ == State::kIrregular) out.hold_reasons |= kHoldIrregular;
    inside_ = false;
    out.relative_signal = out.phase = out.predicted = kNaN;
    out.baseline = baseline();
    out.rate_bpm = cycles_.rate_bpm();
    return out;
  }

  const bool completed = cycles_.update(in.t_ns, in.signal);
  const Regularity regularity = periodicity_.update(cycles_, completed, in.t_ns, in.signal);
  predictor_.add(in.t_ns, in.signal);
  follow_baseline(completed, regularity);
  state_ = regularity == Regularity::kRegular
               ? State::kTracking
               : (regularity == Regularity::kIrregular ? State::kIrregular : State::kLearning);
  // Re-qualified by a complete cycle after the stall that the filter judged regular.
  if (requalifying_ && completed && regularity == Regularity::kRegular) {
    requalifying_ = false;
    out.hold_reasons &= ~HoldMask{kHoldRequalifying};
  }
  out.qualified = state_ == State::kTracking && !requalifying_;
  out.cycle_completed = out.qualified && completed;
  out.baseline = baseline();
  out.phase = cycles_.phase(in.t_ns);
  out.rate_bpm = cycles_.rate_bpm();
  out.predicted = config_.prediction_horizon_s > 0.0 ? predictor_.predict(config_.prediction_horizon_s) : in.signal;
  out.relative_signal = out.predicted - out.baseline;

  if (state_ == State::kLearning) out.hold_reasons |= kHoldLearning;
  if (state_ == State::kIrregular) out.hold_reasons |= kHoldIrregular;
  if (state_ == State::kTracking && !have_reference_) {
    reference_baseline_ = out.baseline;
    have_reference_ = true;
  }
  if (have_reference_ && std::abs(out.baseline - reference_baseline_) > config_.max_baseline_drift)
    out.hold_reasons |= kHoldBaselineDrift;

  // Phase gating decides on the phase the horizon ahead, like amplitude gating on the
  // predicted signal.
  const auto horizon_ns = static_cast<std::int64_t>(config_.prediction_horizon_s * 1e9);
  const bool window = config_.mode == GateMode::kAmplitude ? in_window(out.relative_signal, cycles_.median_amplitude())
                                                           : in_phase_window(cycles_.phase(in.t_ns + horizon_ns));
  if (!window) out.hold_reasons |= kHoldOutOfWindow;
  out.beam_enable = out.hold_reasons == 0;
  return out;
}

}  // namespace respgate
