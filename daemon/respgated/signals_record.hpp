#pragma once
// The SIGNALS record of a session file: one published decision and the
// signals it was made from, as the JSON object docs/recording-format.md describes.
// Keys: seq, t_ns, has_frame, beam_enable, hold_reasons (the mask), hold (its names),
// regions [{name, displacement_mm, volume_ml, valid_points, fit_residual_mm, coverage,
// energy_mm2}], gating_region, gating_quantity, gating_signal, baseline, window_lower,
// window_upper, breathing_rate_bpm, phase, alpha, breathing_type, gate_mode; in breath-hold mode
// also breath_hold_state, breath_holding, hold_time_s, hold_time_left_s, breath_holds,
// last_hold_s, breath_hold_reference_pending. NaN is written as null.
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"

namespace respgate {

[[nodiscard]] std::string signals_record_json(const FrameResult& result, const std::vector<std::string>& region_names);

}  // namespace respgate
