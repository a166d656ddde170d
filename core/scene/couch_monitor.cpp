#include "core/scene/couch_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace respgate {

CouchMonitor::CouchMonitor(const CameraIntrinsics& intrinsics, CouchDetectionParams detection, CouchCheckParams check)
    : rays_(intrinsics), detector_(detection), params_(check) {
  cloud_.resize(intrinsics.width, intrinsics.height);
}

CouchCheck CouchMonitor::check(const Frame& frame, const Plane& session_couch) {
  CouchCheck out;
  if (frame.width != rays_.width() || frame.height != rays_.height()) return out;
  cloud_.fill(frame, rays_, params_.min_amplitude);
  const auto found = detector_.detect(cloud_, frame);
  if (!found) return out;
  out.found = true;
  out.support_points = found->support_pixels;
  out.rms_mm = found->fit.rms_mm;
  const double cos_angle = std::clamp(found->fit.plane.normal.dot(session_couch.normal), -1.0, 1.0);
  out.tilt_deg = std::acos(cos_angle) * 180.0 / std::numbers::pi;
  out.shift_mm = found->fit.plane.offset - session_couch.offset;
  out.moved = out.tilt_deg > params_.max_tilt_deg || std::abs(out.shift_mm) > params_.max_shift_mm;
  return out;
}

bool CouchRecheckRule::update(const CouchCheck& check) {
  if (!check.found) {
    if (misses_ < misses_to_hold_) ++misses_;
    if (misses_ >= misses_to_hold_) holding_ = true;
    return holding_;
  }
  misses_ = 0;
  holding_ = check.moved;
  return holding_;
}

}  // namespace respgate
