#pragma once
// Typed fields of a JSON object, each checked where it is read, with a message naming the field
// by its path ("camera.fx"). Shared by the session header (recording_format.cpp), the camera's
// JSON form (camera_json.hpp) and the files that embed it (drivers/calibration/), so that one
// problem reads the same wherever it is found.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace respgate::recording::json_fields {

// A double in the form that tells two close values apart (error messages only).
[[nodiscard]] std::string number_text(double v);
// A short rendering of a JSON value for error messages.
[[nodiscard]] std::string excerpt(const nlohmann::json& value);
// The value at key, or null when the object has no such key.
[[nodiscard]] const nlohmann::json* find_key(const nlohmann::json& object, const char* key);

// Each getter: an absent key is fine when not required (out unchanged, true), "<path> is
// missing" otherwise; a present key of the wrong type or value sets error and returns false.
[[nodiscard]] bool get_string(const nlohmann::json& object, const char* key, const std::string& path, bool required,
                              std::string& out, std::string& error);
// A finite number (JSON integer or float); with positive, > 0 as well.
[[nodiscard]] bool get_double(const nlohmann::json& object, const char* key, const std::string& path, bool required,
                              bool positive, double& out, std::string& error);
// A required JSON integer in [lo, hi].
[[nodiscard]] bool get_int(const nlohmann::json& object, const char* key, const std::string& path, std::int64_t lo,
                           std::int64_t hi, std::int64_t& out, std::string& error);

}  // namespace respgate::recording::json_fields
