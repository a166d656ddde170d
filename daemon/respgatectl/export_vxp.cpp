// The VXP 1.6 layout of Varian RPM's motion data export, as docs/export.md describes it.
#include "export_vxp.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include "core/gating/hold_reasons.hpp"
#include "export_number.hpp"

namespace respgate::ctl {

namespace {

// RPM writes the respiratory wave in cm; Scale_factor says how many mm one unit is.
constexpr double kMmPerAmplitudeUnit = 10.0;

// Holds under which the camera gave no usable position (VXP: lost track or bad video).
constexpr std::uint32_t kNoSignalHolds =
    kHoldNoFreshFrame | kHoldNoCouch | kHoldNoPatient | kHoldLowQuality | kHoldCameraFault | kHoldCouchMoved;

// "YYYY-MM-DDThh:mm:ssZ" as VXP's month-day-year; empty when created_utc has another form.
std::string vxp_date(const std::string& created_utc) {
  if (created_utc.size() < 10 || created_utc[4] != '-' || created_utc[7] != '-') return {};
  for (const int i : {0, 1, 2, 3, 5, 6, 8, 9})
    if (created_utc[i] < '0' || created_utc[i] > '9') return {};
  return created_utc.substr(5, 2) + '-' + created_utc.substr(8, 2) + '-' + created_utc.substr(0, 4);
}

// 'Z' on the sample of each cycle whose phase is nearest 0 (end of inhale), 'P' nearest pi
// (half a cycle later), 0 elsewhere: where the phase crosses 0 or 0.5 between two samples, the
// nearer of the two.
std::vector<char> phase_marks(const std::vector<const ExportRow*>& rows) {
  std::vector<char> marks(rows.size(), 0);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double before = rows[i - 1]->phase, now = rows[i]->phase;
    if (!std::isfinite(before) || !std::isfinite(now)) continue;
    if (now < before - 0.5) {
      marks[1.0 - before < now ? i - 1 : i] = 'Z';
    } else if (before < 0.5 && now >= 0.5) {
      marks[0.5 - before < now - 0.5 ? i - 1 : i] = 'P';
    }
  }
  return marks;
}

std::string header_text(const ExportTable& table, const std::vector<const ExportRow*>& rows,
                        const VxpOptions& options) {
  const double study_s = static_cast<double>(rows.back()->t_ns - rows.front()->t_ns) * 1e-9;
  std::string text =
      "[Header]\nCRC=0\nVersion=1.6\nData_layout=amplitude,phase,timestamp,validflag,ttlin,mark,ttlout\n";
  text += "Patient_ID=" + options.patient_id + '\n';
  text += "Date=" + vxp_date(table.header.created_utc) + '\n';
  text += "Total_study_time=";
  append_fixed(text, study_s, 3);
  text += "\nSamples_per_second=";
  append_number(text, table.header.frame_rate_hz);
  text += "\nScale_factor=";
  append_fixed(text, kMmPerAmplitudeUnit, 1);
  return text + "\n[Data]\n";
}

std::string data_line(const ExportRow& r, std::int64_t origin_ns, char mark) {
  const bool usable = std::isfinite(r.gating_signal) && vxp_valid_flag(r) != -1;
  std::string line;
  append_fixed(line, usable ? r.gating_signal / kMmPerAmplitudeUnit : 0.0, 4);
  line += ',';
  append_fixed(line, std::isfinite(r.phase) ? vxp_phase_rad(r.phase) : 0.0, 4);
  line += ',' + std::to_string(std::llround(static_cast<double>(r.t_ns - origin_ns) * 1e-6));
  line += ',' + std::to_string(vxp_valid_flag(r)) + ",0,";  // ttlin: respgate has no scanner input
  if (mark != 0) line += mark;
  line += r.beam_enable ? ",1\n" : ",0\n";
  return line;
}

}  // namespace

double vxp_phase_rad(double phase) { return 2.0 * std::numbers::pi * phase; }

int vxp_valid_flag(const ExportRow& row) {
  if (!row.has_frame || !std::isfinite(row.gating_signal) || (row.hold_reasons & kNoSignalHolds) != 0) return -1;
  if ((row.hold_reasons & kHoldIrregular) != 0 || !std::isfinite(row.phase)) return -2;
  return 0;
}

bool write_export_vxp(std::FILE* out, const ExportTable& table, const VxpOptions& options, std::string& error) {
  if (options.patient_id.find_first_of("\r\n") != std::string::npos) {
    error = "the patient id must be one line";
    return false;
  }
  std::vector<const ExportRow*> rows;
  for (const ExportRow& row : table.rows) {
    if (!row.has_frame) continue;  // a VXP row is a sample of the camera
    if (row.gating_quantity == "volume_ml") {
      error = "decision on frame " + std::to_string(row.seq) +
              " gated on volume_ml: VXP's amplitude is a position (use --format csv)";
      return false;
    }
    rows.push_back(&row);
  }
  if (rows.empty()) {
    error = "the session has no decision made on a frame";
    return false;
  }
  const std::vector<char> marks = phase_marks(rows);
  if (std::fputs(header_text(table, rows, options).c_str(), out) < 0) {
    error = "write failed";
    return false;
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (std::fputs(data_line(*rows[i], rows.front()->t_ns, marks[i]).c_str(), out) < 0) {
      error = "write failed";
      return false;
    }
  }
  if (std::fflush(out) != 0) {
    error = "write failed";
    return false;
  }
  return true;
}

}  // namespace respgate::ctl
