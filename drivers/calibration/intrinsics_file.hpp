#pragma once
// Camera intrinsics on disk: the optical calibration written by respgate-calibrate optical.
// A small JSON file (docs/optical-calibration.md):
//   {"format": "respgate-camera-intrinsics", "version": 1, "width": 200, "height": 200,
//    "fx": .., "fy": .., "cx": .., "cy": .., "k1": .., "k2": .., "k3": .., "p1": .., "p2": ..,
//    "rms_px": .., "views_used": ["frame 3", ...]}
// Pixel coordinates with pixel centres at integers, the OpenCV distortion model
// (core/camera/camera_model.hpp). The camera's keys are the session header's camera
// (core/recording/camera_json.hpp): written and checked by the same code, with the same
// messages, naming the key.
#include <optional>
#include <string>
#include <vector>

#include "core/camera/camera_model.hpp"

namespace respgate {

struct IntrinsicsCalibration {
  CameraIntrinsics camera;
  double rms_px = 0.0;                  // overall reprojection error of the views used
  std::vector<std::string> views_used;  // the views the calibration rests on, by name
};

inline constexpr int kIntrinsicsFileVersion = 1;

// Writes the file (replacing it). False, with error set, on failure.
[[nodiscard]] bool save_intrinsics_calibration(const IntrinsicsCalibration& calibration, const std::string& path,
                                               std::string& error);
// Reads and checks a file: the camera's JSON form, then what a calibrated camera must be (at
// least 8x8 pixels, the principal point inside the image, distortion coefficients within
// +-100 radial and +-1 tangential). nullopt, with error naming the problem (the key and what is
// wrong with it), on failure.
[[nodiscard]] std::optional<IntrinsicsCalibration> load_intrinsics_calibration(const std::string& path,
                                                                               std::string& error);

}  // namespace respgate
