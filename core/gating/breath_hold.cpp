#include "core/gating/breath_hold.hpp"

#include <algorithm>
#include <cmath>

namespace respgate {

namespace {
double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
}  // namespace

const char* breath_hold_state_name(BreathHoldState state) {
  switch (state) {
    case BreathHoldState::kNoBaseline: return "no_baseline";
    case BreathHoldState::kFreeBreathing: return "free_breathing";
    case BreathHoldState::kAboveBand: return "above_band";
    case BreathHoldState::kSettling: return "settling";
    case BreathHoldState::kInWindow: return "in_window";
    case BreathHoldState::kHoldExceeded: return "hold_exceeded";
  }
  return "unknown";
}

bool BreathHoldGate::set_band(double lower, double upper) {
  if (!std::isfinite(lower) || !std::isfinite(upper) || !(lower < upper)) return false;
  params_.lower = lower;
  params_.upper = upper;
  settled_ = false;  // the new band must be settled in afresh
  return true;
}

void BreathHoldGate::request_reference(const BreathHoldBandBounds& bounds) {
  reference_pending_ = true;
  reference_bounds_ = bounds;
  settled_ = false;
}

void BreathHoldGate::reset() {
  const bool pending = reference_pending_;
  const BreathHoldBandBounds bounds = reference_bounds_;
  *this = BreathHoldGate(params_);
  reference_pending_ = pending;
  reference_bounds_ = bounds;
}

void BreathHoldGate::resettle() {
  run_ = Run{};  // the next sample starts the stability run, and with it the settling
  settled_ = false;
}

// The level's spread since the run began; a sample that widens it beyond the tolerance starts
// a new run, and the settling of a hold in progress with it.
void BreathHoldGate::track_stability(std::int64_t t_ns, double level) {
  const double lo = std::min(run_.min, level), hi = std::max(run_.max, level);
  if (run_.count == 0 || hi - lo > params_.stability_tolerance) {
    run_ = Run{t_ns, level, level, level, 1};
    settle_from_ns_ = t_ns;
    return;
  }
  run_.min = lo;
  run_.max = hi;
  run_.sum += level;
  ++run_.count;
}

// A stable run as long as the settling time sets the target, when its band is within bounds.
void BreathHoldGate::maybe_adopt_reference(std::int64_t t_ns) {
  if (run_.count == 0 || seconds(t_ns - run_.start_ns) < params_.settling_s) return;
  const double mean = run_.sum / run_.count, half = params_.reference_half_width;
  const BreathHoldBandBounds& b = reference_bounds_;
  if (mean - half < b.min_lower || mean + half > b.max_upper || 2.0 * half > b.max_width) return;
  params_.lower = mean - half;
  params_.upper = mean + half;
  reference_pending_ = false;
  // The hold began no later than the stable run; it settles in its new band from now on.
  hold_start_ns_ = holding_ ? std::min(hold_start_ns_, run_.start_ns) : run_.start_ns;
  holding_ = true;
  settled_ = false;
  settle_from_ns_ = t_ns;
}

void BreathHoldGate::enter_band(std::int64_t t_ns) {
  holding_ = true;
  hold_start_ns_ = t_ns;
  settle_from_ns_ = t_ns;
  settled_ = exceeded_ = counted_ = false;
}

void BreathHoldGate::leave_band(std::int64_t t_ns) {
  if (counted_) {
    last_hold_s_ = seconds(t_ns - hold_start_ns_);
    total_hold_s_ += last_hold_s_;
  }
  holding_ = settled_ = exceeded_ = counted_ = false;
}

BreathHoldState BreathHoldGate::in_band_state(std::int64_t t_ns, bool& settled_now) {
  if (exceeded_ || seconds(t_ns - hold_start_ns_) > params_.max_hold_s) {
    exceeded_ = true;  // until the level has left the band
    return BreathHoldState::kHoldExceeded;
  }
  if (reference_pending_) return BreathHoldState::kSettling;  // no band to settle in yet
  if (!settled_ && seconds(t_ns - settle_from_ns_) >= params_.settling_s) {
    settled_ = settled_now = true;
    if (!counted_) ++holds_;
    counted_ = true;
  }
  return settled_ ? BreathHoldState::kInWindow : BreathHoldState::kSettling;
}

BreathHoldOutput BreathHoldGate::output(std::int64_t t_ns, BreathHoldState state) const {
  BreathHoldOutput o;
  o.state = state;
  o.holding = holding_;
  o.reference_pending = reference_pending_;
  if (holding_) {
    o.hold_s = seconds(t_ns - hold_start_ns_);
    o.time_left_s = std::max(0.0, params_.max_hold_s - o.hold_s);
  }
  switch (state) {
    case BreathHoldState::kNoBaseline: o.hold_reasons = kHoldNoBaseline; break;
    case BreathHoldState::kFreeBreathing:
    case BreathHoldState::kAboveBand: o.hold_reasons = kHoldOutOfWindow; break;
    case BreathHoldState::kSettling: o.hold_reasons = kHoldSettling; break;
    case BreathHoldState::kHoldExceeded: o.hold_reasons = kHoldHoldTimeExceeded; break;
    case BreathHoldState::kInWindow: break;
  }
  if (reference_pending_) o.hold_reasons |= kHoldTakingReference;
  return o;
}

BreathHoldOutput BreathHoldGate::update(std::int64_t t_ns, double level, bool baseline_known) {
  if (!baseline_known) {
    run_ = Run{};
    return output(t_ns, BreathHoldState::kNoBaseline);
  }
  track_stability(t_ns, level);
  if (reference_pending_) maybe_adopt_reference(t_ns);
  if (level < params_.lower || level > params_.upper) {
    if (holding_) leave_band(t_ns);
    return output(t_ns, level < params_.lower ? BreathHoldState::kFreeBreathing : BreathHoldState::kAboveBand);
  }
  if (!holding_) enter_band(t_ns);
  bool settled_now = false;
  BreathHoldOutput o = output(t_ns, in_band_state(t_ns, settled_now));
  o.settled_now = settled_now;
  return o;
}

BreathHoldOutput BreathHoldGate::unusable(std::int64_t t_ns, bool baseline_known) {
  resettle();
  if (!baseline_known) return output(t_ns, BreathHoldState::kNoBaseline);
  if (!holding_) return output(t_ns, BreathHoldState::kFreeBreathing);
  if (seconds(t_ns - hold_start_ns_) > params_.max_hold_s) exceeded_ = true;
  return output(t_ns, exceeded_ ? BreathHoldState::kHoldExceeded : BreathHoldState::kSettling);
}

}  // namespace respgate
