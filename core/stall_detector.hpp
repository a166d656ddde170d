#pragma once
// Stalls after which the gate must re-qualify (Gate::requalify): the gate has not seen the
// patient for longer than the frame timeout. The processing loop reports each frame it takes;
// a stall is a gap longer than the timeout between the capture times of consecutive frames.
// That covers every way of not seeing the patient:
//   - the source silent (a camera stamps the exposure time, so its next frame shows the gap);
//   - the daemon itself suspended (SIGSTOP/SIGCONT, a stopped VM): the source keeps its time,
//     and the frames of the pause are lost (the frame pool holds a few frames only) or never
//     captured;
//   - processing so far behind that the pool dropped frames.
// Frames that are merely late (processing or acquisition delayed, every frame still taken in
// order) are no stall: the gate has seen every sample; such decisions hold with
// processing_overrun or no_fresh_frame and nothing more. This is what keeps a loaded host from
// re-qualifying over and over although the gate saw the whole breathing curve.
// frame() returns true once, for the first frame after a stall: re-qualify before deciding it.
// Pure computation, allocation-free.
#include <cstdint>

namespace respgate {

class StallDetector {
 public:
  explicit StallDetector(std::int64_t timeout_ns) : timeout_ns_(timeout_ns) {}

  bool frame(std::int64_t capture_ns) {
    const bool stall = have_capture_ && capture_ns - last_capture_ns_ > timeout_ns_;
    have_capture_ = true;
    last_capture_ns_ = capture_ns;
    return stall;
  }

 private:
  std::int64_t timeout_ns_;
  std::int64_t last_capture_ns_ = 0;
  bool have_capture_ = false;
};

}  // namespace respgate
