#include "core/amplitude_gate.hpp"

#include <cmath>

namespace respgate {

void AmplitudeGate::reset() {
  head_ = size_ = 0;
  first_t_ns_ = -1;
}

GateOutput AmplitudeGate::update(const GateInput& in) {
  GateOutput out;
  out.hold_reasons = in.upstream;
  if (!in.armed) out.hold_reasons |= kHoldNotArmed;

  const bool usable = std::isfinite(in.signal) && in.region_points >= config_.min_region_points;
  if (!usable) out.hold_reasons |= kHoldLowQuality;

  if (usable && (in.upstream & (kHoldNoFreshFrame | kHoldCameraFault)) == 0) {
    if (first_t_ns_ < 0) first_t_ns_ = in.t_ns;
    // Push, keeping the deque increasing so its front is the window's minimum.
    while (size_ > 0 && deque_[(head_ + size_ - 1) % kCapacity].value >= in.signal) --size_;
    if (size_ == kCapacity) {  // cannot happen at sane frame rates; drop the oldest
      head_ = (head_ + 1) % kCapacity;
      --size_;
    }
    deque_[(head_ + size_) % kCapacity] = Sample{in.t_ns, in.signal};
    ++size_;
    const auto window_ns = static_cast<std::int64_t>(config_.baseline_window_s * 1e9);
    while (size_ > 0 && deque_[head_].t_ns < in.t_ns - window_ns) {
      head_ = (head_ + 1) % kCapacity;
      --size_;
    }
  }
  const bool learned = first_t_ns_ >= 0 &&
                       in.t_ns - first_t_ns_ >= static_cast<std::int64_t>(config_.baseline_window_s * 1e9);
  if (!learned || size_ == 0) out.hold_reasons |= kHoldLearning;

  if (size_ > 0) {
    out.baseline = deque_[head_].value;
    out.relative_signal = usable ? in.signal - out.baseline : std::nan("");
    if (!usable || !(out.relative_signal >= config_.window_lower && out.relative_signal <= config_.window_upper))
      out.hold_reasons |= kHoldOutOfWindow;
  } else {
    out.relative_signal = std::nan("");
    out.hold_reasons |= kHoldOutOfWindow;
  }
  out.beam_enable = out.hold_reasons == 0;
  return out;
}

}  // namespace respgate
