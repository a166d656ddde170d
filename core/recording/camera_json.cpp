#include "core/recording/camera_json.hpp"

#include <cmath>
#include <cstdint>
#include <utility>

#include "core/recording/json_fields.hpp"

namespace respgate::recording {

namespace {

// The floating-point fields, in the order of the JSON form.
std::pair<const char*, double CameraIntrinsics::*> const kNumbers[] = {
    {"fx", &CameraIntrinsics::fx}, {"fy", &CameraIntrinsics::fy}, {"cx", &CameraIntrinsics::cx},
    {"cy", &CameraIntrinsics::cy}, {"k1", &CameraIntrinsics::k1}, {"k2", &CameraIntrinsics::k2},
    {"k3", &CameraIntrinsics::k3}, {"p1", &CameraIntrinsics::p1}, {"p2", &CameraIntrinsics::p2},
};

}  // namespace

std::optional<nlohmann::ordered_json> camera_to_json(const CameraIntrinsics& camera, const std::string& prefix,
                                                     std::string& error) {
  nlohmann::ordered_json object = nlohmann::ordered_json::object();
  object["width"] = camera.width;
  object["height"] = camera.height;
  for (const auto& [key, field] : kNumbers) {
    const double v = camera.*field;
    if (!std::isfinite(v)) {
      error = prefix + key + " is not finite";
      return std::nullopt;
    }
    object[key] = v;
  }
  return object;
}

std::optional<CameraIntrinsics> camera_from_json(const nlohmann::json& object, const std::string& prefix,
                                                 int max_width_px, int max_height_px, std::string& error) {
  using json_fields::get_double;
  using json_fields::get_int;
  std::int64_t width = 0, height = 0;
  if (!get_int(object, "width", prefix + "width", 1, max_width_px, width, error) ||
      !get_int(object, "height", prefix + "height", 1, max_height_px, height, error))
    return std::nullopt;
  CameraIntrinsics camera;
  camera.width = static_cast<int>(width);
  camera.height = static_cast<int>(height);
  for (const auto& [key, field] : kNumbers) {
    // A focal length of zero or below has no image; every other field may have any sign.
    const bool positive = field == &CameraIntrinsics::fx || field == &CameraIntrinsics::fy;
    if (!get_double(object, key, prefix + key, true, positive, camera.*field, error)) return std::nullopt;
  }
  return camera;
}

}  // namespace respgate::recording
