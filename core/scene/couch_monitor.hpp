#pragma once
// The periodic couch re-check: detects the couch again in a recent frame and compares it with
// the plane the session's regions were frozen on. A couch that moved or tilted beyond the
// tolerances invalidates the regions (they are fixed in couch coordinates): the daemon holds
// the beam (couch_moved) until it is back. Costs a couch detection (milliseconds), so the
// daemon runs it on a thread of its own, never on the real-time path.
#include "core/camera/ray_table.hpp"
#include "core/geometry/point_cloud.hpp"
#include "core/scene/couch_detection.hpp"

namespace respgate {

struct CouchCheckParams {
  double max_tilt_deg = 1.0;         // angle between the session's couch normal and today's
  double max_shift_mm = 5.0;         // change of the camera's distance to the couch plane
  std::uint16_t min_amplitude = 40;  // the pipeline's (PipelineConfig::min_amplitude): the same points
};

struct CouchCheck {
  bool found = false;  // a couch was detected at all
  double tilt_deg = 0.0;
  double shift_mm = 0.0;
  bool moved = true;               // not found counts as moved: fail-safe
  std::size_t support_points = 0;  // points on the plane found (0: none found)
  double rms_mm = 0.0;             // of those points about the plane
};

// The rule that turns re-check results into the couch_moved hold, as a safety engineer
// reads them:
//  - a couch found where the session's was (within the tolerances): in place. Clears the
//    hold and the count of misses.
//  - a couch found elsewhere (shifted or tilted beyond the tolerances): evidence that the couch
//    moved. Holds at once.
//  - no couch found in one frame: not evidence that the couch moved (a noisy frame, a hand or
//    a blanket over the couch strips for a moment). The previous verdict stands, and the
//    pipeline's per-frame couch check (the session's couch pixels must still lie on the
//    session's plane) keeps guarding every frame meanwhile. misses_to_hold such re-checks in
//    a row hold: the couch can no longer be confirmed.
class CouchRecheckRule {
 public:
  explicit CouchRecheckRule(int misses_to_hold = 3) : misses_to_hold_(misses_to_hold < 1 ? 1 : misses_to_hold) {}
  // Takes one re-check result; returns whether the beam is held (couch_moved) from now on.
  bool update(const CouchCheck& check);
  [[nodiscard]] bool holding() const { return holding_; }
  [[nodiscard]] int consecutive_misses() const { return misses_; }
  [[nodiscard]] int misses_to_hold() const { return misses_to_hold_; }

 private:
  int misses_to_hold_;
  int misses_ = 0;
  bool holding_ = false;  // the session's couch was just found: in place until a re-check says otherwise
};

class CouchMonitor {
 public:
  CouchMonitor(const CameraIntrinsics& intrinsics, CouchDetectionParams detection = {}, CouchCheckParams check = {});
  // frame: a frame as the pipeline's points were built from (Pipeline::filtered_frame(): with
  // the calibration and the filters), since session_couch was detected on such a frame. A raw
  // frame is noisier (the couch strips beside the patient break up) and, with a distance
  // calibration, offset by the calibration's correction (read as a shifted couch).
  CouchCheck check(const Frame& frame, const Plane& session_couch);
  [[nodiscard]] const CouchDetector& detector() const { return detector_; }

 private:
  RayTable rays_;
  PointCloud cloud_;
  CouchDetector detector_;
  CouchCheckParams params_;
};

}  // namespace respgate
