// The session header as JSON (both directions), CRC-32, record type names. See
// docs/recording-format.md.
#include "core/recording/recording_format.hpp"

#include <zlib.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <utility>

namespace respgate::recording {

namespace {

using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;

std::string number_text(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// The first number of the header that JSON cannot hold (NaN, an infinity), by its key; null
// when every one is finite.
const char* non_finite_key(const SessionHeader& header) {
  const CameraIntrinsics& c = header.camera;
  const std::pair<const char*, double> numbers[] = {
      {"camera.fx", c.fx},
      {"camera.fy", c.fy},
      {"camera.cx", c.cx},
      {"camera.cy", c.cy},
      {"camera.k1", c.k1},
      {"camera.k2", c.k2},
      {"camera.k3", c.k3},
      {"camera.p1", c.p1},
      {"camera.p2", c.p2},
      {"camera.depth_unit_mm", static_cast<double>(header.depth_unit_mm)},
      {"camera.modulation_hz", header.modulation_hz.value_or(0.0)},
      {"frame_rate_hz", header.frame_rate_hz},
  };
  for (const auto& [key, value] : numbers)
    if (!std::isfinite(value)) return key;
  return nullptr;
}

// A short rendering of a JSON value for error messages.
std::string json_excerpt(const Json& value) {
  std::string text = value.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text;
}

// Each getter: nullptr when the key is absent (or null, where optional); sets error and returns
// false when it is present with a wrong type or value.
const Json* find_key(const Json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end()) return nullptr;
  return &*it;
}

bool get_string(const Json& object, const char* key, const char* path, bool required, std::string& out,
                std::string& error) {
  const Json* value = find_key(object, key);
  if (value == nullptr) {
    if (required) error = std::string(path) + " is missing";
    return !required;
  }
  if (!value->is_string()) {
    error = std::string(path) + " must be a string (got " + json_excerpt(*value) + ")";
    return false;
  }
  out = value->get_ref<const std::string&>();
  return true;
}

// A finite number (JSON integer or float); optionally > 0.
bool get_double(const Json& object, const char* key, const char* path, bool required, bool positive, double& out,
                std::string& error) {
  const Json* value = find_key(object, key);
  if (value == nullptr) {
    if (required) error = std::string(path) + " is missing";
    return !required;
  }
  if (!value->is_number()) {
    error = std::string(path) + " must be a number (got " + json_excerpt(*value) + ")";
    return false;
  }
  const double v = value->get<double>();
  if (!std::isfinite(v) || (positive && !(v > 0.0))) {
    error = std::string(path) + " must be a " + (positive ? "positive " : "") + "finite number (got " + number_text(v) +
            ")";
    return false;
  }
  out = v;
  return true;
}

// An integer in [lo, hi].
bool get_int(const Json& object, const char* key, const char* path, std::int64_t lo, std::int64_t hi, std::int64_t& out,
             std::string& error) {
  const Json* value = find_key(object, key);
  if (value == nullptr) {
    error = std::string(path) + " is missing";
    return false;
  }
  if (!value->is_number_integer()) {
    error = std::string(path) + " must be an integer (got " + json_excerpt(*value) + ")";
    return false;
  }
  const bool too_big = value->is_number_unsigned() && value->get<std::uint64_t>() > static_cast<std::uint64_t>(hi);
  const std::int64_t v = too_big ? hi : value->get<std::int64_t>();
  if (too_big || v < lo || v > hi) {
    error = std::string(path) + " = " + json_excerpt(*value) + " is out of range [" + std::to_string(lo) + ", " +
            std::to_string(hi) + "]";
    return false;
  }
  out = v;
  return true;
}

bool parse_format_version(const Json& root, SessionHeader& h, std::string& error) {
  const Json* version = find_key(root, "format_version");
  if (version == nullptr) {
    error = "format_version is missing";
    return false;
  }
  if (!version->is_number_integer() || version->get<std::int64_t>() != kFormatVersion) {
    error = "format_version " + json_excerpt(*version) + " is not supported (this reader reads version " +
            std::to_string(kFormatVersion) + ")";
    return false;
  }
  h.format_version = kFormatVersion;
  return true;
}

bool parse_source(const Json& root, SessionHeader& h, std::string& error) {
  const Json* source = find_key(root, "source");
  if (source == nullptr) return true;
  if (!source->is_object()) {
    error = "source must be an object";
    return false;
  }
  return get_string(*source, "kind", "source.kind", false, h.source.kind, error) &&
         get_string(*source, "model", "source.model", false, h.source.model, error) &&
         get_string(*source, "serial", "source.serial", false, h.source.serial, error) &&
         get_string(*source, "notes", "source.notes", false, h.source.notes, error);
}

// camera's depth unit and kind, and the modulation frequency of raw-phase sessions.
bool parse_depth(const Json& camera, SessionHeader& h, std::string& error) {
  double unit = 0.0;
  if (!get_double(camera, "depth_unit_mm", "camera.depth_unit_mm", true, true, unit, error)) return false;
  if (unit > static_cast<double>(FLT_MAX) || !(static_cast<float>(unit) > 0.0f)) {
    error = "camera.depth_unit_mm = " + number_text(unit) + " is out of the range of a float";
    return false;
  }
  h.depth_unit_mm = static_cast<float>(unit);
  if (!get_string(camera, "depth_kind", "camera.depth_kind", true, h.depth_kind, error)) return false;
  if (h.depth_kind != "radial" && h.depth_kind != "z") {
    error = "camera.depth_kind \"" + h.depth_kind.substr(0, 40) + "\" is not \"radial\" or \"z\"";
    return false;
  }
  h.modulation_hz.reset();
  if (const Json* modulation = find_key(camera, "modulation_hz"); modulation != nullptr && !modulation->is_null()) {
    double hz = 0.0;
    if (!get_double(camera, "modulation_hz", "camera.modulation_hz", true, true, hz, error)) return false;
    h.modulation_hz = hz;
  }
  return true;
}

// camera: size (within the reader's limits), intrinsics, depth unit and kind, modulation.
bool parse_camera(const Json& root, const ReaderLimits& limits, SessionHeader& h, std::string& error) {
  const Json* camera = find_key(root, "camera");
  if (camera == nullptr || !camera->is_object()) {
    error = camera == nullptr ? "camera is missing" : "camera must be an object";
    return false;
  }
  std::int64_t width = 0, height = 0;
  if (!get_int(*camera, "width", "camera.width", 1, std::max(1, limits.max_width), width, error) ||
      !get_int(*camera, "height", "camera.height", 1, std::max(1, limits.max_height), height, error)) {
    return false;
  }
  if (width > limits.max_width || height > limits.max_height) {
    error = "camera size " + std::to_string(width) + "x" + std::to_string(height) + " is over the limit";
    return false;
  }
  CameraIntrinsics& c = h.camera;
  c.width = static_cast<int>(width);
  c.height = static_cast<int>(height);
  if (!get_double(*camera, "fx", "camera.fx", true, true, c.fx, error) ||
      !get_double(*camera, "fy", "camera.fy", true, true, c.fy, error) ||
      !get_double(*camera, "cx", "camera.cx", true, false, c.cx, error) ||
      !get_double(*camera, "cy", "camera.cy", true, false, c.cy, error) ||
      !get_double(*camera, "k1", "camera.k1", true, false, c.k1, error) ||
      !get_double(*camera, "k2", "camera.k2", true, false, c.k2, error) ||
      !get_double(*camera, "k3", "camera.k3", true, false, c.k3, error) ||
      !get_double(*camera, "p1", "camera.p1", true, false, c.p1, error) ||
      !get_double(*camera, "p2", "camera.p2", true, false, c.p2, error)) {
    return false;
  }
  return parse_depth(*camera, h, error);
}

bool parse_truth_channels(const Json& root, const ReaderLimits& limits, SessionHeader& h, std::string& error) {
  h.truth_channels.clear();
  const Json* channels = find_key(root, "truth_channels");
  if (channels == nullptr) return true;
  if (!channels->is_array()) {
    error = "truth_channels must be an array of strings";
    return false;
  }
  if (channels->size() > limits.max_truth_values) {
    error = "truth_channels has " + std::to_string(channels->size()) + " names, over the limit of " +
            std::to_string(limits.max_truth_values);
    return false;
  }
  for (std::size_t i = 0; i < channels->size(); ++i) {
    const Json& name = (*channels)[i];
    if (!name.is_string()) {
      error = "truth_channels[" + std::to_string(i) + "] must be a string";
      return false;
    }
    h.truth_channels.push_back(name.get<std::string>());
  }
  return true;
}

bool parse_header(const Json& root, const ReaderLimits& limits, SessionHeader& h, std::string& error) {
  if (!root.is_object()) {
    error = "session header is not a JSON object";
    return false;
  }
  return parse_format_version(root, h, error) &&
         get_string(root, "created_utc", "created_utc", false, h.created_utc, error) &&
         get_string(root, "room_id", "room_id", false, h.room_id, error) && parse_source(root, h, error) &&
         parse_camera(root, limits, h, error) &&
         get_double(root, "frame_rate_hz", "frame_rate_hz", true, true, h.frame_rate_hz, error) &&
         parse_truth_channels(root, limits, h, error);
}

}  // namespace

std::optional<std::string> header_to_json(const SessionHeader& header, std::string& error) {
  if (const char* key = non_finite_key(header)) {
    error = std::string("session header: ") + key + " is not finite";
    return std::nullopt;
  }
  const CameraIntrinsics& c = header.camera;
  OrderedJson source = OrderedJson::object();
  source["kind"] = header.source.kind;
  source["model"] = header.source.model;
  source["serial"] = header.source.serial;
  source["notes"] = header.source.notes;

  OrderedJson camera = OrderedJson::object();
  camera["width"] = c.width;
  camera["height"] = c.height;
  camera["fx"] = c.fx;
  camera["fy"] = c.fy;
  camera["cx"] = c.cx;
  camera["cy"] = c.cy;
  camera["k1"] = c.k1;
  camera["k2"] = c.k2;
  camera["k3"] = c.k3;
  camera["p1"] = c.p1;
  camera["p2"] = c.p2;
  // A float widened to double is exact, and so is the way back.
  camera["depth_unit_mm"] = static_cast<double>(header.depth_unit_mm);
  camera["depth_kind"] = header.depth_kind;
  if (header.modulation_hz) camera["modulation_hz"] = *header.modulation_hz;

  OrderedJson root = OrderedJson::object();
  root["format_version"] = header.format_version;
  root["created_utc"] = header.created_utc;
  root["room_id"] = header.room_id;
  root["source"] = std::move(source);
  root["camera"] = std::move(camera);
  root["frame_rate_hz"] = header.frame_rate_hz;
  root["truth_channels"] = header.truth_channels;
  // nlohmann writes doubles in the shortest form that reads back to the same bits; invalid
  // UTF-8 in a string becomes U+FFFD rather than an exception.
  return root.dump(-1, ' ', false, OrderedJson::error_handler_t::replace);
}

std::optional<SessionHeader> header_from_json(const std::string& json, const ReaderLimits& limits, std::string& error) {
  if (json.size() > limits.max_header_bytes) {
    error = "session header of " + std::to_string(json.size()) + " bytes is over the limit of " +
            std::to_string(limits.max_header_bytes);
    return std::nullopt;
  }
  Json root;
  try {
    root = Json::parse(json);
  } catch (const Json::parse_error& e) {
    error = "session header is not valid JSON (at byte " + std::to_string(e.byte) + "): " + e.what();
    return std::nullopt;
  } catch (const std::exception& e) {
    error = std::string("session header is not valid JSON: ") + e.what();
    return std::nullopt;
  }
  SessionHeader header;
  try {
    if (!parse_header(root, limits, header, error)) return std::nullopt;
  } catch (const std::exception& e) {  // not expected: every access above is type-checked
    error = std::string("session header: ") + e.what();
    return std::nullopt;
  }
  return header;
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  if (size == 0) return crc;
  return static_cast<std::uint32_t>(::crc32_z(crc, data, size));
}

const char* record_type_name(std::uint16_t type) {
  switch (type) {
    case static_cast<std::uint16_t>(RecordType::kFrame): return "FRAME";
    case static_cast<std::uint16_t>(RecordType::kTruth): return "TRUTH";
    case static_cast<std::uint16_t>(RecordType::kEvent): return "EVENT";
    case static_cast<std::uint16_t>(RecordType::kSignals): return "SIGNALS";
    case static_cast<std::uint16_t>(RecordType::kRawPhase): return "RAW_PHASE";
    default: return "unknown";
  }
}

}  // namespace respgate::recording
