#pragma once
// The one JSON form of the camera intrinsics: the "camera" object of a session header
// (docs/recording-format.md) and the top level of the intrinsics file that respgate-calibrate
// optical writes (drivers/calibration/intrinsics_file.hpp). Keys width, height (pixels), fx, fy,
// cx, cy (pixels), k1, k2, k3, p1, p2 (the OpenCV distortion model, core/camera/camera_model.hpp).
// Each caller names where the object sits (prefix "camera." in a header, "" in the intrinsics
// file), and every message names the field by that path.
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/camera/camera_model.hpp"

namespace respgate::recording {

// The intrinsics' keys in the order above. A non-finite number (JSON cannot hold it) gives
// nullopt, with error "<prefix>k1 is not finite".
[[nodiscard]] std::optional<nlohmann::ordered_json> camera_to_json(const CameraIntrinsics& camera,
                                                                   const std::string& prefix, std::string& error);

// The intrinsics' keys of object, every one required and checked: width in 1..max_width_px and
// height in 1..max_height_px (JSON integers), fx and fy positive finite numbers, the rest finite
// numbers. Other keys of object are not looked at. nullopt, with error naming "<prefix>key" and
// what is wrong with it, on failure.
[[nodiscard]] std::optional<CameraIntrinsics> camera_from_json(const nlohmann::json& object, const std::string& prefix,
                                                               int max_width_px, int max_height_px, std::string& error);

}  // namespace respgate::recording
