#pragma once
// `respgatectl export --format vxp`: a file laid out as Varian RPM's VXP 1.6 motion data export
// ([Header] then [Data] rows amplitude,phase,timestamp,validflag,ttlin,mark,ttlout), one row
// per decision made on a frame. What maps to what, and what is approximated: docs/export.md.
#include <cstdio>
#include <string>

#include "export_rows.hpp"

namespace respgate::ctl {

struct VxpOptions {
  std::string patient_id = "Anonymous";
};

// Writes the table to out; false with error set when the session cannot be written as VXP
// (no decision on a frame, or a surrogate that is not a displacement: VXP's amplitude is a
// position) or a write failed.
bool write_export_vxp(std::FILE* out, const ExportTable& table, const VxpOptions& options, std::string& error);

// The VXP phase (radians, 0 .. 2 pi) of respgate's phase (cycle fraction, 0 = end of inhale).
double vxp_phase_rad(double phase);
// The VXP valid flag of a decision: 0 a valid, periodic signal; -1 no usable signal (no frame,
// camera, couch or patient fault, low quality); -2 not periodic (irregular, or the phase not
// yet known).
int vxp_valid_flag(const ExportRow& row);

}  // namespace respgate::ctl
