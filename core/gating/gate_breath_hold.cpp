// The gate in breath-hold mode: the free-breathing cycles give the baseline, the breath-hold
// state machine (core/gating/breath_hold.hpp) the window test.
#include <cmath>
#include <limits>

#include "core/gating/gate.hpp"

namespace respgate {

bool Gate::set_breath_hold_band(double lower, double upper) {
  if (!breath_hold_.set_band(lower, upper)) return false;
  config_.breath_hold = breath_hold_.params();
  config_.mode = GateMode::kBreathHold;
  return true;
}

void Gate::request_breath_hold_reference(const BreathHoldBandBounds& bounds) {
  breath_hold_.request_reference(bounds);
  config_.mode = GateMode::kBreathHold;
}

void Gate::update_breath_hold(const GateInput& in, bool usable, GateOutput& out) {
  if (!usable) {
    out.breath_hold = breath_hold_.unusable(in.t_ns, have_reference_);
    out.hold_reasons |= kHoldLowQuality | kHoldOutOfWindow | out.breath_hold.hold_reasons;
    out.relative_signal = out.phase = out.predicted = std::numeric_limits<double>::quiet_NaN();
    out.baseline = have_reference_ ? reference_baseline_ : cycles_.median_exhale_end();
    out.rate_bpm = cycles_.rate_bpm();
    return;
  }
  // Free breathing between the holds keeps the cycle detector and the drift check going; the
  // baseline is the one learned once breathing was regular (a hold is no regular cycle).
  const bool completed = cycles_.update(in.t_ns, in.signal);
  const Regularity regularity = periodicity_.update(cycles_, completed, in.t_ns, in.signal);
  predictor_.add(in.t_ns, in.signal);
  state_ = regularity == Regularity::kRegular
               ? State::kTracking
               : (regularity == Regularity::kIrregular ? State::kIrregular : State::kLearning);
  if (state_ == State::kTracking && !have_reference_) {
    reference_baseline_ = cycles_.median_exhale_end();
    have_reference_ = true;
  }
  out.baseline = have_reference_ ? reference_baseline_ : cycles_.median_exhale_end();
  out.phase = cycles_.phase(in.t_ns);
  out.rate_bpm = cycles_.rate_bpm();
  out.predicted = config_.prediction_horizon_s > 0.0 ? predictor_.predict(config_.prediction_horizon_s) : in.signal;
  out.relative_signal = out.predicted - out.baseline;
  if (have_reference_ && std::abs(cycles_.median_exhale_end() - reference_baseline_) > config_.max_baseline_drift)
    out.hold_reasons |= kHoldBaselineDrift;

  out.breath_hold = breath_hold_.update(in.t_ns, out.relative_signal, have_reference_);
  config_.breath_hold.lower = breath_hold_.params().lower;  // a reference hold may have set the band
  config_.breath_hold.upper = breath_hold_.params().upper;
  out.hold_reasons |= out.breath_hold.hold_reasons;
  // Re-qualified by a hold that settled on samples after the stall.
  if (requalifying_ && out.breath_hold.settled_now) {
    requalifying_ = false;
    out.hold_reasons &= ~HoldMask{kHoldRequalifying};
  }
  out.qualified = out.breath_hold.state == BreathHoldState::kInWindow && !requalifying_;
  out.cycle_completed = false;  // qualification runs from the settling to the end of the hold
  out.beam_enable = out.hold_reasons == 0;
}

}  // namespace respgate
