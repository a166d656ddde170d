#include "core/gating/hold_reasons.hpp"

namespace respgate {

namespace {
constexpr const char* kNames[] = {
    "not_armed",   "no_fresh_frame", "no_couch",           "no_patient",       "out_of_window",    "learning",
    "low_quality", "camera_fault",   "frame_gap",          "watchdog",         "shutting_down",    "couch_moved",
    "irregular",   "baseline_drift", "processing_overrun", "recording_failed", "duplicate_daemon", "requalifying",
    "no_baseline", "settling",       "hold_time_exceeded", "taking_reference"};
}

std::string describe_hold_reasons(HoldMask mask) {
  if (mask == 0) return "none";
  std::string out;
  for (unsigned bit = 0; bit < 32; ++bit) {
    if ((mask & (1u << bit)) == 0) continue;
    if (!out.empty()) out += '|';
    out += bit < std::size(kNames) ? std::string(kNames[bit]) : "bit" + std::to_string(bit);
  }
  return out;
}

}  // namespace respgate
