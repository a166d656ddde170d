#include "drivers/calibration/intrinsics_file.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/recording/camera_json.hpp"
#include "core/recording/json_fields.hpp"

namespace respgate {
namespace {

constexpr const char* kFormatName = "respgate-camera-intrinsics";

using Json = nlohmann::json;

// Beyond this the file is not a camera of ours (the recording reader's default limit too).
constexpr int kMaxSidePx = 4096;

// Every value of the file in the range of a camera that can be calibrated (beyond the checks of
// the camera's JSON form, which a session header of any size passes too); "" when it is, or
// what is out of range.
std::string check_ranges(const IntrinsicsCalibration& c) {
  const CameraIntrinsics& k = c.camera;
  if (k.width < 8 || k.width > kMaxSidePx || k.height < 8 || k.height > kMaxSidePx)
    return "image size " + std::to_string(k.width) + "x" + std::to_string(k.height) + " out of range (8.." +
           std::to_string(kMaxSidePx) + ")";
  if (!(k.fx > 0.0 && k.fy > 0.0)) return "fx and fy must be positive";
  if (k.cx < 0.0 || k.cx > k.width - 1 || k.cy < 0.0 || k.cy > k.height - 1)
    return "principal point (cx, cy) outside the image";
  for (const double d : {k.k1, k.k2, k.k3})
    if (std::abs(d) > 100.0) return "a radial distortion coefficient (k1, k2, k3) beyond +-100";
  for (const double d : {k.p1, k.p2})
    if (std::abs(d) > 1.0) return "a tangential distortion coefficient (p1, p2) beyond +-1";
  if (!(c.rms_px >= 0.0) || !std::isfinite(c.rms_px)) return "rms_px must be a finite number, not negative";
  return {};
}

}  // namespace

bool save_intrinsics_calibration(const IntrinsicsCalibration& calibration, const std::string& path,
                                 std::string& error) {
  if (const std::string why = check_ranges(calibration); !why.empty()) {
    error = "not written: " + why;
    return false;
  }
  const std::optional<nlohmann::ordered_json> camera = recording::camera_to_json(calibration.camera, "", error);
  if (!camera) {
    error = "not written: " + error;
    return false;
  }
  // nlohmann::json keeps its keys sorted: the camera's keys go in among the file's own.
  Json j(*camera);
  j["format"] = kFormatName;
  j["version"] = kIntrinsicsFileVersion;
  j["rms_px"] = calibration.rms_px;
  j["views_used"] = calibration.views_used;
  std::ofstream out(path, std::ios::trunc);
  if (!out) {
    error = "cannot open for writing";
    return false;
  }
  out << j.dump(2) << '\n';
  out.close();
  if (!out) {
    error = "writing failed";
    return false;
  }
  return true;
}

std::optional<IntrinsicsCalibration> load_intrinsics_calibration(const std::string& path, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot open";
    return std::nullopt;
  }
  std::stringstream text;
  text << in.rdbuf();
  const Json j = Json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    error = "not a JSON object";
    return std::nullopt;
  }
  if (!j.contains("format") || j["format"] != kFormatName) {
    error = std::string("\"format\" is not \"") + kFormatName + "\" (not a camera intrinsics file)";
    return std::nullopt;
  }
  double version = 0.0;
  if (!recording::json_fields::get_double(j, "version", "version", true, false, version, error)) return std::nullopt;
  if (version != kIntrinsicsFileVersion) {
    error = "version " + j["version"].dump() + " is not supported (this build reads version " +
            std::to_string(kIntrinsicsFileVersion) + ")";
    return std::nullopt;
  }
  IntrinsicsCalibration c;
  const std::optional<CameraIntrinsics> camera = recording::camera_from_json(j, "", kMaxSidePx, kMaxSidePx, error);
  if (!camera) return std::nullopt;
  c.camera = *camera;
  if (!recording::json_fields::get_double(j, "rms_px", "rms_px", true, false, c.rms_px, error)) return std::nullopt;
  if (const auto it = j.find("views_used"); it != j.end()) {
    if (!it->is_array()) {
      error = "\"views_used\" is not a list";
      return std::nullopt;
    }
    for (const Json& v : *it) {
      if (!v.is_string()) {
        error = "\"views_used\" holds a value that is not a string";
        return std::nullopt;
      }
      c.views_used.push_back(v.get<std::string>());
    }
  }
  if (const std::string why = check_ranges(c); !why.empty()) {
    error = why;
    return std::nullopt;
  }
  return c;
}

}  // namespace respgate
