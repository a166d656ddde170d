#include "replay_csv.hpp"

#include <charconv>
#include <cmath>

#include "core/signals/breathing_analysis.hpp"

namespace respgate::ctl {

ReplayCsvWriter::ReplayCsvWriter(std::FILE* out, std::vector<std::string> region_names,
                                 std::vector<std::string> truth_channels)
    : out_(out), region_names_(std::move(region_names)), truth_channels_(std::move(truth_channels)) {}

void ReplayCsvWriter::put(const char* text) { line_ += text; }

void ReplayCsvWriter::put_number(double value) {
  if (std::isnan(value)) {
    line_ += "nan";
    return;
  }
  char text[32];
  const auto r = std::to_chars(text, text + sizeof text, value);
  line_.append(text, r.ptr);
}

void ReplayCsvWriter::put_number(float value) {
  if (std::isnan(value)) {
    line_ += "nan";
    return;
  }
  char text[32];
  const auto r = std::to_chars(text, text + sizeof text, value);
  line_.append(text, r.ptr);
}

const char* ReplayCsvWriter::gate_mode_text(GateMode mode) {
  switch (mode) {
    case GateMode::kAmplitude: return "amplitude";
    case GateMode::kPhase: return "phase";
    case GateMode::kBreathHold: return "breath_hold";
  }
  return "amplitude";
}

// The breath-hold columns: empty state and zeros outside breath-hold mode (the daemon's own
// holds carry the mode of the decision before them).
void ReplayCsvWriter::write_breath_hold(const FrameResult& r) {
  const bool breath_hold = r.gate_mode == GateMode::kBreathHold;
  line_ += ',';
  if (breath_hold && r.gating_region_index >= 0) put(breath_hold_state_name(r.breath_hold.state));
  line_ += ',';
  put_number(r.breath_hold.hold_s);
  line_ += ',';
  put_number(r.breath_hold.time_left_s);
  line_ += ',';
  line_ += std::to_string(r.breath_holds);
}

void ReplayCsvWriter::write_header() {
  line_ = "seq,t_ns";
  for (const auto& name : region_names_) line_ += "," + name + ".displacement_mm," + name + ".volume_ml";
  line_ += ",gating_signal,phase,breathing_type,beam_enable,hold_reasons,window_lower,window_upper";
  line_ += ",gating_region,gating_quantity,gate_mode,phase_lower,phase_upper";
  for (const auto& channel : truth_channels_) line_ += ",truth." + channel;
  line_ += ",breath_hold_state,hold_time_s,hold_time_left_s,breath_holds";
  line_ += '\n';
  std::fputs(line_.c_str(), out_);
}

void ReplayCsvWriter::write_row(const FrameResult& r, const GateConfig& gate) {
  line_ = std::to_string(r.seq);
  line_ += ',';
  line_ += std::to_string(r.capture_ns);
  for (std::size_t i = 0; i < region_names_.size(); ++i) {
    line_ += ',';
    if (static_cast<int>(i) < r.region_count) put_number(r.regions[i].displacement_mm);
    line_ += ',';
    if (static_cast<int>(i) < r.region_count) put_number(r.regions[i].volume_ml);
  }
  line_ += ',';
  put_number(r.gating_signal);
  line_ += ',';
  put_number(r.phase);
  line_ += ',';
  put(breathing_type_name(r.breathing.type));
  put(r.beam_enable ? ",1," : ",0,");
  line_ += std::to_string(r.hold_reasons);
  line_ += ',';
  put_number(r.window_lower);
  line_ += ',';
  put_number(r.window_upper);
  // The surrogate: none for the daemon's own holds (no region index).
  const bool surrogate = r.gating_region_index >= 0;
  line_ += ',';
  if (surrogate && static_cast<std::size_t>(r.gating_region_index) < region_names_.size())
    line_ += region_names_[static_cast<std::size_t>(r.gating_region_index)];
  line_ += ',';
  if (surrogate) put(r.gating_quantity == GatingQuantity::kVolume ? "volume_ml" : "displacement_mm");
  line_ += ',';
  put(gate_mode_text(gate.mode));
  line_ += ',';
  put_number(gate.phase_lower);
  line_ += ',';
  put_number(gate.phase_upper);
  for (std::size_t i = 0; i < truth_channels_.size(); ++i) {
    line_ += ',';
    if (static_cast<int>(i) < r.truth_count) put_number(r.truth[i]);
  }
  write_breath_hold(r);
  line_ += '\n';
  std::fputs(line_.c_str(), out_);
}

}  // namespace respgate::ctl
