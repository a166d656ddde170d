#include "daemon/respgated/signals_record.hpp"

#include <nlohmann/json.hpp>

#include "core/gating/hold_reasons.hpp"
#include "daemon/respgated/commands.hpp"

namespace respgate {

std::string signals_record_json(const FrameResult& r, const std::vector<std::string>& region_names) {
  nlohmann::ordered_json j;
  j["seq"] = r.seq;
  j["t_ns"] = r.capture_ns;
  j["has_frame"] = r.has_frame;
  j["beam_enable"] = r.beam_enable;
  j["hold_reasons"] = r.hold_reasons;
  j["hold"] = describe_hold_reasons(r.hold_reasons);
  nlohmann::ordered_json regions = nlohmann::ordered_json::array();
  for (int i = 0; i < r.region_count && i < kMaxRegions; ++i) {
    const RegionSignal& s = r.regions[static_cast<std::size_t>(i)];
    nlohmann::ordered_json region;
    region["name"] = static_cast<std::size_t>(i) < region_names.size() ? region_names[static_cast<std::size_t>(i)]
                                                                       : "region" + std::to_string(i);
    region["displacement_mm"] = s.displacement_mm;
    region["volume_ml"] = s.volume_ml;
    region["valid_points"] = s.valid_points;
    region["fit_residual_mm"] = s.fit_residual_mm;
    region["coverage"] = s.coverage;
    region["energy_mm2"] = r.breathing.energy_mm2[static_cast<std::size_t>(i)];
    regions.push_back(std::move(region));
  }
  j["regions"] = std::move(regions);
  const int g = r.gating_region_index;
  j["gating_region"] =
      g >= 0 && static_cast<std::size_t>(g) < region_names.size() ? region_names[static_cast<std::size_t>(g)] : "";
  j["gating_quantity"] = r.gating_quantity == GatingQuantity::kVolume ? "volume_ml" : "displacement_mm";
  j["gating_signal"] = r.gating_signal;
  j["baseline"] = r.baseline;
  j["window_lower"] = r.window_lower;
  j["window_upper"] = r.window_upper;
  j["breathing_rate_bpm"] = r.breathing_rate_bpm;
  j["phase"] = r.phase;
  j["alpha"] = r.breathing.alpha;
  j["breathing_type"] = breathing_type_name(r.breathing.type);
  j["gate_mode"] = gate_mode_name(r.gate_mode);
  if (r.gate_mode == GateMode::kBreathHold) {
    j["breath_hold_state"] = breath_hold_state_name(r.breath_hold.state);
    j["breath_holding"] = r.breath_hold.holding;
    j["hold_time_s"] = r.breath_hold.hold_s;
    j["hold_time_left_s"] = r.breath_hold.time_left_s;
    j["breath_holds"] = r.breath_holds;
    j["last_hold_s"] = r.last_hold_s;
    j["breath_hold_reference_pending"] = r.breath_hold.reference_pending;
  }
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace respgate
