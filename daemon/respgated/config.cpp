#include "daemon/respgated/config.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <toml++/toml.h>

namespace respgate {

namespace {

// One configuration key: its documentation, and how to read it into DaemonConfig.
struct KeySpec {
  std::string key;
  std::string default_toml;  // the default as it appears in TOML
  std::string doc;
  // Returns an empty string when accepted, otherwise the reason (the key is added by the caller).
  std::function<std::string(const toml::node&, DaemonConfig&)> apply;
};

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date or time";
  }
}

std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}


KeySpec real(const std::string& key, const std::string& default_toml, const std::string& doc, double lo, double hi,
             std::function<void(DaemonConfig&, double)> set) {
  return {key, default_toml, doc + " [" + show(lo) + " .. " + show(hi) + "]",
          [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_number()) return "expected a number, got " + type_name(n);
            const double v = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
            if (!std::isfinite(v)) return "expected a finite number, got " + show(v);
            if (v < lo || v > hi) return "value " + show(v) + " is outside [" + show(lo) + ", " + show(hi) + "]";
            set(c, v);
            return {};
          }};
}

KeySpec integer(const std::string& key, const std::string& default_toml, const std::string& doc, std::int64_t lo,
                std::int64_t hi, std::function<void(DaemonConfig&, std::int64_t)> set) {
  return {key, default_toml, doc + " [" + std::to_string(lo) + " .. " + std::to_string(hi) + "]",
          [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_integer()) return "expected an integer, got " + type_name(n);
            const std::int64_t v = n.as_integer()->get();
            if (v < lo || v > hi)
              return "value " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
            set(c, v);
            return {};
          }};
}

KeySpec boolean(const std::string& key, const std::string& default_toml, const std::string& doc,
                std::function<void(DaemonConfig&, bool)> set) {
  return {key, default_toml, doc, [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_boolean()) return "expected true or false, got " + type_name(n);
            set(c, n.as_boolean()->get());
            return {};
          }};
}

KeySpec choice(const std::string& key, const std::string& default_value, const std::string& doc,
               const std::vector<std::string>& allowed, std::function<void(DaemonConfig&, const std::string&)> set) {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
  return {key, "\"" + default_value + "\"", doc + " (one of " + list + ")",
          [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_string()) return "expected a string, got " + type_name(n);
            const std::string v = n.as_string()->get();
            for (const auto& a : allowed)
              if (a == v) {
                set(c, v);
                return {};
              }
            return "\"" + v + "\" is not one of " + list;
          }};
}

KeySpec text(const std::string& key, const std::string& default_value, const std::string& doc, std::size_t max_len,
             std::function<void(DaemonConfig&, const std::string&)> set) {
  return {key, "\"" + default_value + "\"", doc, [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_string()) return "expected a string, got " + type_name(n);
            const std::string v = n.as_string()->get();
            if (v.empty() || v.size() > max_len) return "must be 1 to " + std::to_string(max_len) + " characters";
            for (const char ch : v)
              if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
                return "\"" + v + "\" may contain only letters, digits, '-', '_' and '.'";
            set(c, v);
            return {};
          }};
}

HeadDirection parse_head(const std::string& s) {
  if (s == "image_bottom") return HeadDirection::kImageBottom;
  if (s == "image_left") return HeadDirection::kImageLeft;
  if (s == "image_right") return HeadDirection::kImageRight;
  return HeadDirection::kImageTop;
}

const std::vector<KeySpec>& key_specs() {
  static const std::vector<KeySpec> specs = [] {
    std::vector<KeySpec> s;
    // [daemon]
    s.push_back(text("daemon.room_id", "room1", "Treatment room this daemon serves; the DDS key of every topic", 63,
                     [](DaemonConfig& c, const std::string& v) { c.room_id = v; }));
    s.push_back(choice("daemon.log_level", "info", "Log level", {"trace", "debug", "info", "warn", "error"},
                       [](DaemonConfig& c, const std::string& v) { c.log_level = v; }));
    s.push_back(boolean("daemon.realtime", "true",
                        "Run acquisition and processing under SCHED_FIFO with memory locked; when refused, run without and report it",
                        [](DaemonConfig& c, bool v) { c.realtime = v; }));
    s.push_back(integer("daemon.rt_priority", "70", "SCHED_FIFO priority of the real-time threads", 1, 80,
                        [](DaemonConfig& c, std::int64_t v) { c.rt_priority = static_cast<int>(v); }));
    s.push_back(real("daemon.frame_timeout_periods", "1.5",
                     "A frame later than this many frame periods holds the beam (no_fresh_frame)", 1.1, 5.0,
                     [](DaemonConfig& c, double v) { c.frame_timeout_periods = v; }));
    s.push_back(integer("daemon.status_period_ms", "1000", "Period of DaemonStatus samples", 100, 10000,
                        [](DaemonConfig& c, std::int64_t v) { c.status_period_ms = static_cast<int>(v); }));
    s.push_back(real("daemon.couch_check_period_s", "5.0",
                     "The couch is detected again this often, off the real-time path; moved or tilted holds (couch_moved)",
                     0.5, 600.0, [](DaemonConfig& c, double v) { c.couch_check_period_s = v; }));
    // [source]
    s.push_back(choice("source.kind", "sim", "Frame source: the simulated breathing phantom", {"sim"},
                       [](DaemonConfig& c, const std::string& v) { c.source_kind = v; }));
    // [sim]
    s.push_back(integer("sim.width", "200", "Simulated camera width, pixels", 32, 1024,
                        [](DaemonConfig& c, std::int64_t v) { c.sim.width = static_cast<int>(v); }));
    s.push_back(integer("sim.height", "200", "Simulated camera height, pixels", 32, 1024,
                        [](DaemonConfig& c, std::int64_t v) { c.sim.height = static_cast<int>(v); }));
    s.push_back(real("sim.frame_rate_hz", "20.0", "Simulated frame rate", 1.0, 100.0,
                     [](DaemonConfig& c, double v) { c.sim.frame_rate_hz = v; }));
    s.push_back(real("sim.camera_height_mm", "1300.0", "Camera above the couch top", 700.0, 2500.0,
                     [](DaemonConfig& c, double v) { c.sim.camera_height_mm = v; }));
    s.push_back(real("sim.camera_tilt_deg", "2.0", "Camera mount tilt towards the head", -20.0, 20.0,
                     [](DaemonConfig& c, double v) { c.sim.camera_tilt_deg = v; }));
    s.push_back(real("sim.rate_bpm", "15.0", "Breathing rate, breaths per minute", 3.0, 30.0,
                     [](DaemonConfig& c, double v) { c.sim.rate_bpm = v; }));
    s.push_back(real("sim.thorax_amplitude_mm", "4.0", "Peak-to-peak rise of the thorax", 0.0, 40.0,
                     [](DaemonConfig& c, double v) { c.sim.thorax_amplitude_mm = v; }));
    s.push_back(real("sim.abdomen_amplitude_mm", "8.0", "Peak-to-peak rise of the abdomen", 0.0, 40.0,
                     [](DaemonConfig& c, double v) { c.sim.abdomen_amplitude_mm = v; }));
    s.push_back(real("sim.cycle_variation", "0.05", "Relative cycle-to-cycle variation of period and amplitude", 0.0, 0.3,
                     [](DaemonConfig& c, double v) { c.sim.cycle_variation = v; }));
    s.push_back(real("sim.noise_mm", "6.0", "Depth noise sigma on the couch under the camera (falls with amplitude)", 0.0,
                     50.0, [](DaemonConfig& c, double v) { c.sim.noise_mm_at_ref = v; }));
    s.push_back(integer("sim.seed", "1", "Random seed: same seed, same frames", 0, 1'000'000'000,
                        [](DaemonConfig& c, std::int64_t v) { c.sim.seed = static_cast<std::uint64_t>(v); }));
    s.push_back(real("sim.stop_after_s", "-1.0", "Fault test: stop delivering frames after this session time (negative: never)",
                     -1.0, 1e7, [](DaemonConfig& c, double v) { c.sim.stop_after_s = v; }));
    s.push_back(real("sim.garbage_after_s", "-1.0", "Fault test: deliver garbage frames after this session time (negative: never)",
                     -1.0, 1e7, [](DaemonConfig& c, double v) { c.sim.garbage_after_s = v; }));
    s.push_back(real("sim.hang_after_s", "-1.0",
                     "Fault test: the camera driver blocks once, past every timeout, after this session time (negative: never)",
                     -1.0, 1e7, [](DaemonConfig& c, double v) { c.sim.hang_after_s = v; }));
    s.push_back(real("sim.hang_duration_s", "2.0", "Fault test: how long that block lasts", 0.0, 60.0,
                     [](DaemonConfig& c, double v) { c.sim.hang_duration_s = v; }));
    // [pipeline]
    s.push_back(integer("pipeline.min_amplitude", "40", "Pixels with a lower amplitude are invalid", 0, 65535,
                        [](DaemonConfig& c, std::int64_t v) { c.pipeline.min_amplitude = static_cast<std::uint16_t>(v); }));
    s.push_back(choice("pipeline.head_direction", "image_top", "Where the patient's head lies in the image",
                       {"image_top", "image_bottom", "image_left", "image_right"},
                       [](DaemonConfig& c, const std::string& v) { c.pipeline.segmentation.head = parse_head(v); }));
    s.push_back(real("pipeline.patient_min_height_mm", "30.0", "Points this far above the couch belong to the patient", 5.0,
                     200.0, [](DaemonConfig& c, double v) { c.pipeline.segmentation.min_height_mm = v; }));
    // [gate]
    s.push_back(choice("gate.region", "abdomen", "Region whose signal gates the beam", {"thorax", "abdomen"},
                       [](DaemonConfig& c, const std::string& v) { c.gate_region = v; }));
    s.push_back(choice("gate.quantity", "displacement_mm", "Signal of that region", {"displacement_mm", "volume_ml"},
                       [](DaemonConfig& c, const std::string& v) {
                         c.pipeline.gate.quantity = v == "volume_ml" ? GatingQuantity::kVolume : GatingQuantity::kDisplacement;
                       }));
    s.push_back(real("gate.window_lower", "-1.0", "Lower edge of the beam window, relative to the end-exhale baseline (mm or ml)",
                     -1000.0, 1000.0, [](DaemonConfig& c, double v) { c.pipeline.gate.window_lower = v; }));
    s.push_back(real("gate.window_upper", "2.5", "Upper edge of the beam window, relative to the end-exhale baseline (mm or ml)",
                     -1000.0, 1000.0, [](DaemonConfig& c, double v) { c.pipeline.gate.window_upper = v; }));
    s.push_back(real("gate.baseline_window_s", "12.0", "The baseline is the minimum of the signal over this long", 2.0, 60.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.baseline_window_s = v; }));
    s.push_back(integer("gate.min_region_points", "200", "Fewer valid points in the gating region hold (low_quality)", 3,
                        1'000'000, [](DaemonConfig& c, std::int64_t v) { c.pipeline.gate.min_region_points = static_cast<std::uint32_t>(v); }));
    s.push_back(boolean("gate.arm_at_start", "false", "Start armed; allowed only with source.kind = \"sim\" (demos and tests)",
                        [](DaemonConfig& c, bool v) { c.arm_at_start = v; }));
    return s;
  }();
  return specs;
}

void walk(const toml::table& table, const std::string& prefix, DaemonConfig& config, std::vector<ConfigError>& errors) {
  for (auto&& [k, node] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = node.as_table()) {
      walk(*sub, key, config, errors);
      continue;
    }
    const KeySpec* spec = nullptr;
    for (const auto& s : key_specs())
      if (s.key == key) spec = &s;
    if (!spec) {
      errors.push_back({key, "unknown key (respgated --print-config lists every key)"});
      continue;
    }
    if (std::string reason = spec->apply(node, config); !reason.empty()) errors.push_back({key, reason});
  }
}

void check_consistency(DaemonConfig& c, std::vector<ConfigError>& errors) {
  if (!(c.pipeline.gate.window_lower < c.pipeline.gate.window_upper))
    errors.push_back({"gate.window_upper", "must be greater than gate.window_lower (" + show(c.pipeline.gate.window_lower) +
                                               "), got " + show(c.pipeline.gate.window_upper)});
  if (c.arm_at_start && c.source_kind != "sim")
    errors.push_back({"gate.arm_at_start", "allowed only with the simulated source; a clinical source is armed by the operator"});
  const auto& names = region_names_by_index();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == c.gate_region) c.pipeline.gate.region_index = static_cast<int>(i);
  c.sim.depth_unit_mm = 0.25f;
}

}  // namespace

const std::vector<std::string>& region_names_by_index() {
  static const std::vector<std::string> names = {"thorax", "abdomen"};
  return names;
}

std::string ConfigResult::describe_errors(const std::string& origin) const {
  std::string out;
  for (const auto& e : errors) out += origin + ": " + (e.key.empty() ? "" : e.key + ": ") + e.message + "\n";
  return out;
}

ConfigResult parse_config(const std::string& toml_text, const std::string& origin) {
  ConfigResult result;
  toml::table table;
  try {
    table = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << "line " << e.source().begin.line << ", column " << e.source().begin.column << ": " << e.description();
    result.errors.push_back({"", msg.str()});
    return result;
  }
  walk(table, "", result.config, result.errors);
  check_consistency(result.config, result.errors);
  if (!result.ok()) result.config = DaemonConfig{};  // nothing half-applied
  return result;
}

ConfigResult load_config_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ConfigResult r;
    r.errors.push_back({"", "cannot read the file"});
    return r;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path);
}

std::string default_config_toml() {
  std::string out = "# respgated configuration: every key with its default. Remove what you do not change.\n";
  std::string section;
  for (const auto& s : key_specs()) {
    const auto dot = s.key.find('.');
    const std::string sec = s.key.substr(0, dot);
    if (sec != section) {
      out += "\n[" + sec + "]\n";
      section = sec;
    }
    out += "# " + s.doc + "\n" + s.key.substr(dot + 1) + " = " + s.default_toml + "\n";
  }
  return out;
}

}  // namespace respgate
