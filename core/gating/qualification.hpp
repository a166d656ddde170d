#pragma once
// GatingDecision.qualified_since_seq from the gate's per-frame qualification
// (FrameResult::qualified, cycle_completed) and the decision sequence numbers the publisher
// assigns. The value is a decision_seq X such that the gate has been qualified without a break
// on every decision from X on: the start of the newest breathing cycle it completed while
// qualified, or the start of the qualified run if it has completed none since; 0 while not
// qualified. It thus moves forward once per breathing cycle: a reader that saw the stream fall
// silent after decision S and requires qualified_since_seq > S (core/gating/beam_permit.hpp) knows
// that the gate has seen a complete regular cycle after S, whether the daemon stalled (it
// re-qualifies, the run starts anew) or only the link was down (the next cycle that began
// after S completes).
#include <cstdint>

namespace respgate {

class QualificationTracker {
 public:
  // One decision: its decision_seq (increasing), the gate's flags for it. Returns its
  // qualified_since_seq.
  std::uint64_t update(std::uint64_t decision_seq, bool qualified, bool cycle_completed) {
    if (!qualified) {
      since_ = cycle_start_ = 0;
      return 0;
    }
    if (since_ == 0) {
      since_ = cycle_start_ = decision_seq;  // a qualified run begins
    } else if (cycle_completed) {
      since_ = cycle_start_;  // the cycle that just completed began there
      cycle_start_ = decision_seq;
    }
    return since_;
  }

 private:
  std::uint64_t since_ = 0;
  std::uint64_t cycle_start_ = 0;  // decision at which the cycle in progress began
};

}  // namespace respgate
