#pragma once
// Amplitude views for the optical calibration from a recorded session file (.rgrec, read by
// drivers/replay): chosen frames by their sequence number, or every frame.
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/camera/camera_model.hpp"
#include "daemon/respgate-calibrate/optical_calibration.hpp"

namespace respgate {

struct SessionViews {
  std::vector<AmplitudeView> views;  // named "frame <seq>"
  CameraIntrinsics header_camera;    // the intrinsics the session header carries
};

// frames: the sequence numbers to take; empty: every frame. nullopt, with error naming the
// file and the problem (unreadable, a requested frame not in it), on failure.
[[nodiscard]] std::optional<SessionViews> read_session_views(const std::string& path,
                                                             const std::set<std::uint64_t>& frames, std::string& error);

}  // namespace respgate
