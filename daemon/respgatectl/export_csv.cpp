// One row per decision, in file order; the columns are docs/export.md's.
#include "export_csv.hpp"

#include <cmath>
#include <string>

#include "export_number.hpp"

namespace respgate::ctl {

namespace {

const char* unit_of(const std::string& quantity) {
  if (quantity == "displacement_mm") return "mm";
  if (quantity == "volume_ml") return "ml";
  return "";
}

// The capture time of the first decision made on a frame: time_s counts from it.
std::int64_t first_frame_ns(const ExportTable& table) {
  for (const ExportRow& row : table.rows)
    if (row.has_frame) return row.t_ns;
  return 0;
}

std::string header_line(const ExportTable& table) {
  std::string line =
      "seq,t_ns,time_s,has_frame,beam_enable,hold_reasons,hold,gate_mode,gating_region,gating_quantity,gating_unit,"
      "gating_signal,baseline,window_lower,window_upper,phase,phase_lower,phase_upper,breathing_rate_bpm,"
      "breath_hold_state,hold_time_s,hold_time_left_s,breath_holds";
  for (const std::string& name : table.region_names) line += "," + name + ".displacement_mm," + name + ".volume_ml";
  return line + '\n';
}

std::string row_line(const ExportRow& r, std::int64_t origin_ns) {
  std::string line = std::to_string(r.seq) + ',' + std::to_string(r.t_ns) + ',';
  if (r.has_frame) append_fixed(line, static_cast<double>(r.t_ns - origin_ns) * 1e-9, 6);
  line += r.has_frame ? ",1" : ",0";
  line += r.beam_enable ? ",1," : ",0,";
  line += std::to_string(r.hold_reasons) + ',' + r.hold + ',' + r.gate.mode + ',' + r.gating_region + ',' +
          r.gating_quantity + ',' + unit_of(r.gating_quantity);
  for (const double value : {r.gating_signal, r.baseline, r.window_lower, r.window_upper, r.phase, r.gate.phase_lower,
                             r.gate.phase_upper, r.breathing_rate_bpm}) {
    line += ',';
    append_number(line, value);
  }
  line += ',' + r.breath_hold_state;
  for (const double value : {r.hold_time_s, r.hold_time_left_s, r.breath_holds}) {
    line += ',';
    append_number(line, value);
  }
  for (const double value : r.region_values) {
    line += ',';
    append_number(line, value);
  }
  return line + '\n';
}

}  // namespace

bool write_export_csv(std::FILE* out, const ExportTable& table) {
  if (std::fputs(header_line(table).c_str(), out) < 0) return false;
  const std::int64_t origin_ns = first_frame_ns(table);
  for (const ExportRow& row : table.rows)
    if (std::fputs(row_line(row, origin_ns).c_str(), out) < 0) return false;
  return std::fflush(out) == 0;
}

}  // namespace respgate::ctl
