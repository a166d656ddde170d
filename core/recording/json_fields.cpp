#include "core/recording/json_fields.hpp"

#include <cmath>
#include <cstdio>

namespace respgate::recording::json_fields {

using Json = nlohmann::json;

std::string number_text(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::string excerpt(const Json& value) {
  std::string text = value.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text;
}

const Json* find_key(const Json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end()) return nullptr;
  return &*it;
}

bool get_string(const Json& object, const char* key, const std::string& path, bool required, std::string& out,
                std::string& error) {
  const Json* value = find_key(object, key);
  if (value == nullptr) {
    if (required) error = path + " is missing";
    return !required;
  }
  if (!value->is_string()) {
    error = path + " must be a string (got " + excerpt(*value) + ")";
    return false;
  }
  out = value->get_ref<const std::string&>();
  return true;
}

bool get_double(const Json& object, const char* key, const std::string& path, bool required, bool positive, double& out,
                std::string& error) {
  const Json* value = find_key(object, key);
  if (value == nullptr) {
    if (required) error = path + " is missing";
    return !required;
  }
  if (!value->is_number()) {
    error = path + " must be a number (got " + excerpt(*value) + ")";
    return false;
  }
  const double v = value->get<double>();
  if (!std::isfinite(v) || (positive && !(v > 0.0))) {
    error = path + " must be a " + (positive ? "positive " : "") + "finite number (got " + number_text(v) + ")";
    return false;
  }
  out = v;
  return true;
}

bool get_int(const Json& object, const char* key, const std::string& path, std::int64_t lo, std::int64_t hi,
             std::int64_t& out, std::string& error) {
  const Json* value = find_key(object, key);
  if (value == nullptr) {
    error = path + " is missing";
    return false;
  }
  if (!value->is_number_integer()) {
    error = path + " must be an integer (got " + excerpt(*value) + ")";
    return false;
  }
  const bool too_big = value->is_number_unsigned() && value->get<std::uint64_t>() > static_cast<std::uint64_t>(hi);
  const std::int64_t v = too_big ? hi : value->get<std::int64_t>();
  if (too_big || v < lo || v > hi) {
    error =
        path + " = " + excerpt(*value) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return false;
  }
  out = v;
  return true;
}

}  // namespace respgate::recording::json_fields
