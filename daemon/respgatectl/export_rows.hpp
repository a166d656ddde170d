#pragma once
// The decisions of a session file as rows for an export (docs/export.md): every SIGNALS record
// in file order, with the gate's mode and phase window in force (the SIGNALS records do not
// carry them: they come from the header's config_toml when it has one, else respgated's
// defaults, and change with every accepted command's "state").
#include <cstdint>
#include <string>
#include <vector>

#include "core/recording/recording_reader.hpp"

namespace respgate::ctl {

struct GateSettings {
  std::string mode = "amplitude";  // "amplitude" or "phase"
  double phase_lower = 0.35;       // cycle fraction, 0 = end of inhale
  double phase_upper = 0.65;
};

struct ExportRow {
  std::uint64_t seq = 0;
  std::int64_t t_ns = 0;
  bool has_frame = false;
  bool beam_enable = false;
  std::uint32_t hold_reasons = 0;
  std::string hold;  // the names, "none" for 0
  std::string gating_region;
  std::string gating_quantity;  // "displacement_mm" or "volume_ml"
  double gating_signal = 0.0;   // NaN for JSON null; the quantity's unit, above the baseline
  double baseline = 0.0;
  double window_lower = 0.0, window_upper = 0.0;
  double phase = 0.0;  // NaN while unknown
  double breathing_rate_bpm = 0.0;
  // Breath-hold mode only ("" and NaN otherwise): the state, the time in the hold and left.
  std::string breath_hold_state;
  double hold_time_s = 0.0, hold_time_left_s = 0.0, breath_holds = 0.0;
  GateSettings gate;
  std::vector<double> region_values;  // displacement_mm, volume_ml per region of ExportTable
};

struct ExportTable {
  recording::SessionHeader header;
  std::vector<std::string> region_names;  // session_start's, else the first decision's regions
  std::vector<ExportRow> rows;
  std::vector<recording::ReadIssue> issues;  // damage met, with byte offsets
  std::uint64_t issues_reported = 0;
  std::vector<std::string> notes;  // what the export assumed, e.g. for a refused config_toml
};

// Reads path. Throws std::runtime_error naming the path and the problem when the file cannot
// be opened or its header is refused.
ExportTable read_export_table(const std::string& path);

// The gate settings of the header's effective configuration (config_toml, parsed as respgated
// parses its configuration), else respgated's defaults; a config_toml that parser refuses gives
// the defaults and problem says why. header_json is the header's text.
GateSettings gate_settings_from_header(const std::string& header_json, std::string& problem);

}  // namespace respgate::ctl
