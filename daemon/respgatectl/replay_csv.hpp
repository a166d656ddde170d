#pragma once
// The CSV of `respgatectl replay`: one row per frame, columns
//   seq, t_ns, <region>.displacement_mm, <region>.volume_ml (every region, layout order),
//   gating_signal, phase, breathing_type, beam_enable, hold_reasons, window_lower, window_upper
//   (the amplitude window in force), gating_region, gating_quantity (the surrogate the decision
//   used: gating_signal's unit is mm for displacement_mm, ml for volume_ml), gate_mode
//   ("amplitude", "phase" or "breath_hold"), phase_lower, phase_upper (the phase window in
//   force), truth.<channel>..., then breath_hold_state (breath-hold mode; empty otherwise),
//   hold_time_s, hold_time_left_s, breath_holds (0 outside breath-hold mode). In breath-hold
//   mode window_lower, window_upper are the breath-hold band.
// Numbers are written in their shortest exact form (std::to_chars), so equal results give
// byte-identical files and a reader gets back the very values computed; NaN is "nan", and a
// region's cells are empty before the session's regions exist.
#include <cstdio>
#include <string>
#include <vector>

#include "core/gating/gate.hpp"
#include "core/pipeline/pipeline.hpp"

namespace respgate::ctl {

class ReplayCsvWriter {
 public:
  ReplayCsvWriter(std::FILE* out, std::vector<std::string> region_names, std::vector<std::string> truth_channels);
  void write_header();
  // gate: the gate's settings when the row is written (the mode and phase window in force).
  void write_row(const FrameResult& result, const GateConfig& gate);

 private:
  static const char* gate_mode_text(GateMode mode);
  void write_breath_hold(const FrameResult& r);
  void put(const char* text);
  void put_number(double value);
  void put_number(float value);
  std::FILE* out_;
  std::vector<std::string> region_names_;
  std::vector<std::string> truth_channels_;
  std::string line_;
};

}  // namespace respgate::ctl
