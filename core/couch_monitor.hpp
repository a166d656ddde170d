#pragma once
// The periodic couch re-check: detects the couch again in a recent frame and compares it with
// the plane the session's regions were frozen on. A couch that moved or tilted beyond the
// tolerances invalidates the regions (they are fixed in couch coordinates): the daemon holds
// the beam (couch_moved) until it is back. Costs a couch detection (milliseconds), so the
// daemon runs it on a thread of its own, never on the real-time path.
#include "core/couch_detection.hpp"
#include "core/point_cloud.hpp"
#include "core/ray_table.hpp"

namespace respgate {

struct CouchCheckParams {
  double max_tilt_deg = 1.0;   // angle between the session's couch normal and today's
  double max_shift_mm = 5.0;   // change of the camera's distance to the couch plane
  std::uint16_t min_amplitude = 40;
};

struct CouchCheck {
  bool found = false;  // a couch was detected at all
  double tilt_deg = 0.0;
  double shift_mm = 0.0;
  bool moved = true;   // not found counts as moved: fail-safe
};

class CouchMonitor {
 public:
  CouchMonitor(const CameraIntrinsics& intrinsics, CouchDetectionParams detection = {}, CouchCheckParams check = {});
  CouchCheck check(const Frame& frame, const Plane& session_couch);

 private:
  RayTable rays_;
  PointCloud cloud_;
  CouchDetector detector_;
  CouchCheckParams params_;
};

}  // namespace respgate
