#include "drivers/calibration/intrinsics_file.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace respgate {
namespace {

constexpr const char* kFormatName = "respgate-camera-intrinsics";

using Json = nlohmann::json;

// The number at key, finite; error names the key otherwise.
std::optional<double> number_at(const Json& j, const char* key, std::string& error) {
  const auto it = j.find(key);
  if (it == j.end()) {
    error = std::string("\"") + key + "\" is missing";
    return std::nullopt;
  }
  if (!it->is_number()) {
    error = std::string("\"") + key + "\" is not a number";
    return std::nullopt;
  }
  const double v = it->get<double>();
  if (!std::isfinite(v)) {
    error = std::string("\"") + key + "\" is not finite";
    return std::nullopt;
  }
  return v;
}

// Every value of the file in its range; "" when it is, or what is out of range.
std::string check_ranges(const IntrinsicsCalibration& c) {
  const CameraIntrinsics& k = c.camera;
  if (k.width < 8 || k.width > 4096 || k.height < 8 || k.height > 4096)
    return "image size " + std::to_string(k.width) + "x" + std::to_string(k.height) + " out of range (8..4096)";
  if (!(k.fx > 0.0 && k.fy > 0.0)) return "fx and fy must be positive";
  if (k.cx < 0.0 || k.cx > k.width - 1 || k.cy < 0.0 || k.cy > k.height - 1)
    return "principal point (cx, cy) outside the image";
  for (const double d : {k.k1, k.k2, k.k3})
    if (std::abs(d) > 100.0) return "a radial distortion coefficient (k1, k2, k3) beyond +-100";
  for (const double d : {k.p1, k.p2})
    if (std::abs(d) > 1.0) return "a tangential distortion coefficient (p1, p2) beyond +-1";
  if (c.rms_px < 0.0) return "rms_px is negative";
  return {};
}

}  // namespace

bool save_intrinsics_calibration(const IntrinsicsCalibration& calibration, const std::string& path,
                                 std::string& error) {
  if (const std::string why = check_ranges(calibration); !why.empty()) {
    error = "not written: " + why;
    return false;
  }
  const CameraIntrinsics& k = calibration.camera;
  const Json j = {{"format", kFormatName},
                  {"version", kIntrinsicsFileVersion},
                  {"width", k.width},
                  {"height", k.height},
                  {"fx", k.fx},
                  {"fy", k.fy},
                  {"cx", k.cx},
                  {"cy", k.cy},
                  {"k1", k.k1},
                  {"k2", k.k2},
                  {"k3", k.k3},
                  {"p1", k.p1},
                  {"p2", k.p2},
                  {"rms_px", calibration.rms_px},
                  {"views_used", calibration.views_used}};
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
  const auto version = number_at(j, "version", error);
  if (!version) return std::nullopt;
  if (*version != kIntrinsicsFileVersion) {
    error = "version " + j["version"].dump() + " is not supported (this build reads version " +
            std::to_string(kIntrinsicsFileVersion) + ")";
    return std::nullopt;
  }
  IntrinsicsCalibration c;
  CameraIntrinsics& k = c.camera;
  const auto width = number_at(j, "width", error);
  if (!width) return std::nullopt;
  const auto height = number_at(j, "height", error);
  if (!height) return std::nullopt;
  if (*width != std::floor(*width) || *height != std::floor(*height) || *width < 1 || *height < 1 || *width > 1e6 ||
      *height > 1e6) {
    error = "\"width\" and \"height\" must be positive whole numbers";
    return std::nullopt;
  }
  k.width = static_cast<int>(*width);
  k.height = static_cast<int>(*height);
  const std::pair<const char*, double*> fields[] = {{"fx", &k.fx}, {"fy", &k.fy},        {"cx", &k.cx}, {"cy", &k.cy},
                                                    {"k1", &k.k1}, {"k2", &k.k2},        {"k3", &k.k3}, {"p1", &k.p1},
                                                    {"p2", &k.p2}, {"rms_px", &c.rms_px}};
  for (const auto& [key, target] : fields) {
    const auto v = number_at(j, key, error);
    if (!v) return std::nullopt;
    *target = *v;
  }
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
