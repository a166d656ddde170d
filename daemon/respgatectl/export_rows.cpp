// The decisions of a session file as export rows: see export_rows.hpp.
#include "export_rows.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "daemon/respgated/config.hpp"
#include "drivers/replay/file_byte_source.hpp"

namespace respgate::ctl {

namespace {

using Json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double number_or_nan(const Json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_number() ? it->get<double>() : kNaN;
}

std::string string_or_empty(const Json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// Takes the settings a command EVENT's "state" holds.
void update_gate(const Json& state, GateSettings& gate) {
  if (const auto it = state.find("mode"); it != state.end() && it->is_string()) gate.mode = *it;
  if (const auto it = state.find("phase_lower"); it != state.end() && it->is_number())
    gate.phase_lower = it->get<double>();
  if (const auto it = state.find("phase_upper"); it != state.end() && it->is_number())
    gate.phase_upper = it->get<double>();
}

// The session header's JSON text (the reader has checked its length and CRC already).
std::string header_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char length[4] = {};
  in.seekg(8);
  in.read(reinterpret_cast<char*>(length), 4);
  const std::uint32_t n = std::uint32_t{length[0]} | std::uint32_t{length[1]} << 8 | std::uint32_t{length[2]} << 16 |
                          std::uint32_t{length[3]} << 24;
  std::string text(n, '\0');
  in.read(text.data(), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error(path + ": the session header cannot be read again");
  return text;
}

std::vector<std::string> region_names_of(const Json& array) {
  std::vector<std::string> names;
  if (!array.is_array()) return names;
  for (const Json& item : array) {
    if (item.is_string()) names.push_back(item.get<std::string>());
    if (item.is_object() && item.contains("name") && item["name"].is_string())
      names.push_back(item["name"].get<std::string>());
  }
  return names;
}

ExportRow row_of(const Json& s, std::int64_t record_t_ns, const GateSettings& gate,
                 const std::vector<std::string>& region_names) {
  ExportRow row;
  row.seq = s.value("seq", std::uint64_t{0});
  row.t_ns = s.contains("t_ns") && s["t_ns"].is_number_integer() ? s["t_ns"].get<std::int64_t>() : record_t_ns;
  row.has_frame = s.value("has_frame", true);
  row.beam_enable = s.value("beam_enable", false);
  row.hold_reasons = s.value("hold_reasons", std::uint32_t{0});
  row.hold = string_or_empty(s, "hold");
  row.gating_region = string_or_empty(s, "gating_region");
  row.gating_quantity = string_or_empty(s, "gating_quantity");
  row.gating_signal = number_or_nan(s, "gating_signal");
  row.baseline = number_or_nan(s, "baseline");
  row.window_lower = number_or_nan(s, "window_lower");
  row.window_upper = number_or_nan(s, "window_upper");
  row.phase = number_or_nan(s, "phase");
  row.breathing_rate_bpm = number_or_nan(s, "breathing_rate_bpm");
  row.breath_hold_state = string_or_empty(s, "breath_hold_state");
  row.hold_time_s = number_or_nan(s, "hold_time_s");
  row.hold_time_left_s = number_or_nan(s, "hold_time_left_s");
  row.breath_holds = number_or_nan(s, "breath_holds");
  row.gate = gate;
  // The record's own mode where it has one: the mode the gate decided in.
  if (const std::string mode = string_or_empty(s, "gate_mode"); !mode.empty()) row.gate.mode = mode;
  row.region_values.assign(2 * region_names.size(), kNaN);
  if (const auto regions = s.find("regions"); regions != s.end() && regions->is_array()) {
    for (const Json& region : *regions) {
      if (!region.is_object()) continue;
      const std::string name = string_or_empty(region, "name");
      for (std::size_t i = 0; i < region_names.size(); ++i) {
        if (region_names[i] != name) continue;
        row.region_values[2 * i] = number_or_nan(region, "displacement_mm");
        row.region_values[2 * i + 1] = number_or_nan(region, "volume_ml");
      }
    }
  }
  return row;
}

}  // namespace

GateSettings gate_settings_from_header(const std::string& header_json, std::string& problem) {
  GateSettings gate;
  const Json header = Json::parse(header_json, nullptr, false);
  if (!header.is_object() || !header.contains("config_toml") || !header["config_toml"].is_string()) return gate;
  // The daemon's own parser, so that a key the text leaves out has the default it ran with.
  const ConfigResult config = parse_config(header["config_toml"].get<std::string>(), "config_toml");
  if (!config.ok()) {
    problem = "the header's config_toml is refused (" + config.describe_errors("config_toml") +
              "): the gate's mode and phase window are respgated's defaults until the first command";
    while (!problem.empty() && problem.back() == '\n') problem.pop_back();
    return gate;
  }
  const GateConfig& g = config.config.pipeline.gate;
  gate.mode = g.mode == GateMode::kPhase ? "phase" : (g.mode == GateMode::kBreathHold ? "breath_hold" : "amplitude");
  gate.phase_lower = g.phase_lower;
  gate.phase_upper = g.phase_upper;
  return gate;
}

ExportTable read_export_table(const std::string& path) {
  FileByteSource file(path);
  recording::RecordingReader reader(file);
  if (!reader.open()) throw std::runtime_error(path + ": " + reader.error());
  ExportTable table;
  table.header = reader.header();
  std::string problem;
  GateSettings gate = gate_settings_from_header(header_text(path), problem);
  if (!problem.empty()) table.notes.push_back(problem);
  recording::RecordView record;
  while (reader.next(record)) {
    const bool event = record.type == static_cast<std::uint16_t>(recording::RecordType::kEvent);
    if (!event && record.type != static_cast<std::uint16_t>(recording::RecordType::kSignals)) continue;
    const Json j = Json::parse(recording::payload_text(record), nullptr, false);
    if (!j.is_object()) {
      table.issues.push_back({record.offset, "record is not a JSON object: left out"});
      continue;
    }
    if (event) {
      const std::string kind = string_or_empty(j, "kind");
      if (kind == "session_start" && table.region_names.empty())
        table.region_names = region_names_of(j.value("region_names", Json::array()));
      if (kind == "command" && j.value("accepted", false) && j.contains("state") && j["state"].is_object())
        update_gate(j["state"], gate);
      continue;
    }
    if (table.region_names.empty()) table.region_names = region_names_of(j.value("regions", Json::array()));
    try {
      table.rows.push_back(row_of(j, record.t_ns, gate, table.region_names));
    } catch (const Json::exception& e) {  // a key of the wrong type: the decision cannot be exported
      table.issues.push_back({record.offset, std::string("SIGNALS record left out: ") + e.what()});
    }
  }
  for (const recording::ReadIssue& issue : reader.issues()) table.issues.push_back(issue);
  table.issues_reported = reader.issues_reported();
  return table;
}

}  // namespace respgate::ctl
