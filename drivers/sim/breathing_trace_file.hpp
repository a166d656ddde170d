#pragma once
// Recorded breathing traces as phantom waveforms (mm, min 0, resampled by linear interpolation):
// - external-marker CSV (`"Frame";"Timestamp";"x";"y";"z"`, `;` separators, decimal commas,
//   Timestamp in ms): the axis with the most breathing motion (the largest variance about
//   its moving mean over 10 s, so that slow drift does not count).
// - Varian RPM VXP 1.6 (`[Data]`, then rows amplitude(cm),phase,timestamp(ms),...): the
//   amplitude, cm -> mm.
// Rows whose time does not increase (a stray row at t = 0 ends some marker files) are
// skipped. Neither format says which way is inhale, so the trace is turned so that its
// median lies nearer its minimum: breathing dwells at end-exhale, and the minimum becomes
// full exhale. A trace that dwells at end-inhale is therefore turned upside down: this
// reader assumes the usual dwell.
// Chosen by extension (.csv, .vxp). Throws std::runtime_error naming the file and the problem.
#include <filesystem>

#include "drivers/sim/breathing_waveform.hpp"

namespace respgate {

[[nodiscard]] BreathingWaveform read_breathing_trace(const std::filesystem::path& path, double sample_period_s = 0.05);

}  // namespace respgate
