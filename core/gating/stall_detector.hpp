#pragma once
// Stalls after which the gate must re-qualify (Gate::requalify): the gate has not seen the
// patient, or the daemon has not decided, for longer than the stall timeout. Two signs:
//   - a gap between the capture times of consecutive frames (the source was silent: a camera
//     stamps the exposure time, so its next frame shows the gap; or frames were lost because
//     processing fell so far behind that the pool dropped them);
//   - a gap between the loop's consecutive decisions (the daemon itself was suspended:
//     SIGSTOP/SIGCONT, a stopped VM). A source that delivers the frames of the pause in a burst
//     afterwards (the simulator does, up to a second; a camera's buffers may) shows no capture
//     gap, but the LINAC saw silence all the same.
// Frames that are merely late while decisions keep coming (a loaded host) are no stall: they
// hold with processing_overrun, and the gate has seen every sample.
// The decision gap uses its own, longer timeout (at least two frame periods): on a host without
// real-time scheduling one late wake-up of the processing thread must not cost the patient a
// breathing cycle of beam-off, while any pause the LINAC can see (its deadline is at least
// three periods by default) still re-qualifies.
// frame() returns true once, for the first frame after a stall: re-qualify before deciding it.
// Pure computation, allocation-free.
#include <cstdint>

namespace respgate {

class StallDetector {
 public:
  StallDetector(std::int64_t capture_gap_timeout_ns, std::int64_t decision_gap_timeout_ns)
      : capture_gap_timeout_ns_(capture_gap_timeout_ns), decision_gap_timeout_ns_(decision_gap_timeout_ns) {}

  // A frame captured at capture_ns, about to be decided at now_ns (monotonic).
  bool frame(std::int64_t capture_ns, std::int64_t now_ns) {
    const bool capture_gap = have_capture_ && capture_ns - last_capture_ns_ > capture_gap_timeout_ns_;
    have_capture_ = true;
    last_capture_ns_ = capture_ns;
    decided(now_ns);
    const bool stall = capture_gap || decision_gap_seen_;
    decision_gap_seen_ = false;
    return stall;
  }
  // A decision without a frame (no_fresh_frame) at now_ns. A gap before it is remembered for
  // the next frame: after SIGCONT the loop may hold for want of a frame before the burst.
  void decided(std::int64_t now_ns) {
    if (have_decision_ && now_ns - last_decision_ns_ > decision_gap_timeout_ns_) decision_gap_seen_ = true;
    have_decision_ = true;
    last_decision_ns_ = now_ns;
  }

 private:
  std::int64_t capture_gap_timeout_ns_;
  std::int64_t decision_gap_timeout_ns_;
  std::int64_t last_capture_ns_ = 0;
  std::int64_t last_decision_ns_ = 0;
  bool have_capture_ = false;
  bool have_decision_ = false;
  bool decision_gap_seen_ = false;
};

}  // namespace respgate
