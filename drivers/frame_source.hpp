#pragma once
// Where frames come from: the simulated phantom, a recorded session, or a real camera.
// The acquisition thread calls read() in a loop; read() blocks until the next frame is
// due (a source paces itself) and fills a preallocated frame without allocating.
#include <chrono>
#include <string>
#include <vector>

#include "core/camera/camera_model.hpp"
#include "core/camera/frame.hpp"

namespace respgate {

enum class ReadStatus {
  kFrame,    // out holds a new frame
  kTimeout,  // nothing arrived within the timeout (the source may have stalled)
  kFault,    // the source failed; out is not valid
  kEnd,      // a finite source (replay) has no more frames
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  [[nodiscard]] virtual const CameraIntrinsics& intrinsics() const = 0;
  [[nodiscard]] virtual double frame_rate_hz() const = 0;
  [[nodiscard]] virtual float depth_unit_mm() const = 0;
  // Names of the ground-truth channels carried in Frame::truth (empty for real cameras).
  [[nodiscard]] virtual const std::vector<std::string>& truth_channels() const = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
  // out must have been resized to intrinsics().width x height.
  virtual ReadStatus read(Frame& out, std::chrono::nanoseconds timeout) = 0;
  // Closes the device and opens it again, after a fault or a silence: a camera that was
  // unplugged and plugged back, or a driver whose stream stalled. True when the source is open
  // again (its next reads may still fail: the caller judges the frames, not this answer); false
  // while it cannot be opened, or for a source that cannot be reopened at all (the default:
  // a recorded session). Called by the acquisition thread only, never in steady state; must
  // return within 100 ms (the acquisition thread beats between attempts, not during one), so
  // a driver that needs longer does its work in steps over several calls.
  virtual bool reopen() { return false; }
};

}  // namespace respgate
