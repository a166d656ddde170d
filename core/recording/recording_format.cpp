// The session header as JSON (both directions), CRC-32, record type names. See
// docs/recording-format.md.
#include "core/recording/recording_format.hpp"

#include "core/recording/camera_json.hpp"
#include "core/recording/json_fields.hpp"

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

using json_fields::find_key;
using json_fields::get_double;
using json_fields::get_string;
using json_fields::number_text;

// The first number of the header outside its camera intrinsics that JSON cannot hold (NaN, an
// infinity), by its key; null when every one is finite. The intrinsics are checked by
// camera_to_json.
const char* non_finite_key(const SessionHeader& header) {
  const std::pair<const char*, double> numbers[] = {
      {"camera.depth_unit_mm", static_cast<double>(header.depth_unit_mm)},
      {"camera.modulation_hz", header.modulation_hz.value_or(0.0)},
      {"frame_rate_hz", header.frame_rate_hz},
  };
  for (const auto& [key, value] : numbers)
    if (!std::isfinite(value)) return key;
  return nullptr;
}

bool parse_format_version(const Json& root, SessionHeader& h, std::string& error) {
  const Json* version = find_key(root, "format_version");
  if (version == nullptr) {
    error = "format_version is missing";
    return false;
  }
  if (!version->is_number_integer() || version->get<std::int64_t>() != kFormatVersion) {
    error = "format_version " + json_fields::excerpt(*version) + " is not supported (this reader reads version " +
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
  const std::optional<CameraIntrinsics> intrinsics =
      camera_from_json(*camera, "camera.", std::max(1, limits.max_width), std::max(1, limits.max_height), error);
  if (!intrinsics) return false;
  if (intrinsics->width > limits.max_width || intrinsics->height > limits.max_height) {
    error = "camera size " + std::to_string(intrinsics->width) + "x" + std::to_string(intrinsics->height) +
            " is over the limit";
    return false;
  }
  h.camera = *intrinsics;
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

// The optional keys of what ran and of a session in several files.
bool parse_run(const Json& root, SessionHeader& h, std::string& error) {
  if (!get_string(root, "software_version", "software_version", false, h.software_version, error) ||
      !get_string(root, "config_toml", "config_toml", false, h.config_toml, error) ||
      !get_string(root, "config_sha256", "config_sha256", false, h.config_sha256, error) ||
      !get_string(root, "session_id", "session_id", false, h.session_id, error))
    return false;
  h.file_index = 0;
  const Json* index = find_key(root, "file_index");
  if (index == nullptr) return true;
  if (!index->is_number_integer() || index->get<std::int64_t>() < 0 ||
      index->get<std::int64_t>() > std::numeric_limits<int>::max()) {
    error = "file_index " + json_fields::excerpt(*index) + " is not an integer >= 0";
    return false;
  }
  h.file_index = static_cast<int>(index->get<std::int64_t>());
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
         parse_truth_channels(root, limits, h, error) && parse_run(root, h, error);
}

}  // namespace

std::optional<std::string> header_to_json(const SessionHeader& header, std::string& error) {
  std::optional<OrderedJson> camera = camera_to_json(header.camera, "camera.", error);
  if (!camera) {
    error = "session header: " + error;
    return std::nullopt;
  }
  if (const char* key = non_finite_key(header)) {
    error = std::string("session header: ") + key + " is not finite";
    return std::nullopt;
  }
  OrderedJson source = OrderedJson::object();
  source["kind"] = header.source.kind;
  source["model"] = header.source.model;
  source["serial"] = header.source.serial;
  source["notes"] = header.source.notes;

  // A float widened to double is exact, and so is the way back.
  (*camera)["depth_unit_mm"] = static_cast<double>(header.depth_unit_mm);
  (*camera)["depth_kind"] = header.depth_kind;
  if (header.modulation_hz) (*camera)["modulation_hz"] = *header.modulation_hz;

  OrderedJson root = OrderedJson::object();
  root["format_version"] = header.format_version;
  root["created_utc"] = header.created_utc;
  root["room_id"] = header.room_id;
  root["source"] = std::move(source);
  root["camera"] = std::move(*camera);
  root["frame_rate_hz"] = header.frame_rate_hz;
  root["truth_channels"] = header.truth_channels;
  // Only when set: the header of a writer without them stays byte for byte as it was.
  if (!header.software_version.empty()) root["software_version"] = header.software_version;
  if (!header.config_toml.empty()) root["config_toml"] = header.config_toml;
  if (!header.config_sha256.empty()) root["config_sha256"] = header.config_sha256;
  if (!header.session_id.empty()) {
    root["session_id"] = header.session_id;
    root["file_index"] = header.file_index;
  }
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
