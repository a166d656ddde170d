#include "daemon/respgated/dds_messages.hpp"

#include "daemon/respgated/commands.hpp"
#include "ipc/topics.hpp"

namespace respgate {

respgate_v1_GatingDecision to_decision(const FrameResult& r, const DecisionContext& ctx) {
  respgate_v1_GatingDecision d{};
  ipc::copy_bounded(d.room_id, ctx.room_id);
  d.frame_seq = r.seq;
  d.capture_ns = r.capture_ns;
  d.decision_ns = ctx.decision_ns;
  d.decision_utc_ns = ctx.decision_utc_ns;
  d.decision_seq = ctx.decision_seq;
  d.qualified_since_seq = ctx.qualified_since_seq;
  // Fail-safe at the edge as well: the beam flag is derived from the mask, never set alone.
  d.hold_reasons = r.hold_reasons;
  d.beam_enable = r.beam_enable && r.hold_reasons == 0;
  ipc::copy_bounded(d.gating_region, ctx.gating_region);
  ipc::copy_bounded(d.gating_quantity, ctx.gating_quantity);
  d.gating_signal = static_cast<float>(r.gating_signal);
  d.window_lower = static_cast<float>(r.window_lower);
  d.window_upper = static_cast<float>(r.window_upper);
  ipc::copy_bounded(d.gate_mode, gate_mode_name(r.gate_mode));
  const bool breath_hold = r.gate_mode == GateMode::kBreathHold;
  ipc::copy_bounded(d.breath_hold_state, breath_hold ? breath_hold_state_name(r.breath_hold.state) : "");
  d.breath_holding = breath_hold && r.breath_hold.holding;
  d.hold_time_s = static_cast<float>(r.breath_hold.hold_s);
  d.hold_time_left_s = static_cast<float>(r.breath_hold.time_left_s);
  d.breath_holds = r.breath_holds;
  d.last_hold_s = static_cast<float>(r.last_hold_s);
  d.breath_hold_reference_pending = r.breath_hold.reference_pending;
  return d;
}

respgate_v1_RespiratorySample to_sample(const FrameResult& r, const std::string& room_id,
                                        const std::vector<std::string>& region_names, std::int64_t capture_utc_ns,
                                        std::array<respgate_v1_RegionSignal, kMaxRegions>& regions_storage) {
  respgate_v1_RespiratorySample s{};
  ipc::copy_bounded(s.room_id, room_id);
  s.frame_seq = r.seq;
  s.capture_ns = r.capture_ns;
  s.capture_utc_ns = capture_utc_ns;
  const auto n = static_cast<std::size_t>(std::min<int>(r.region_count, kMaxRegions));
  for (std::size_t i = 0; i < n; ++i) {
    respgate_v1_RegionSignal& out = regions_storage[i];
    out = {};
    ipc::copy_bounded(out.name, i < region_names.size() ? region_names[i] : std::string("region") + std::to_string(i));
    out.displacement_mm = r.regions[i].displacement_mm;
    out.volume_ml = r.regions[i].volume_ml;
    out.valid_points = r.regions[i].valid_points;
    out.fit_residual_mm = r.regions[i].fit_residual_mm;
    out.coverage = r.regions[i].coverage;
    out.energy_mm2 = r.breathing.energy_mm2[i];
  }
  s.regions._buffer = regions_storage.data();
  s.regions._length = static_cast<std::uint32_t>(n);
  s.regions._maximum = static_cast<std::uint32_t>(kMaxRegions);
  s.regions._release = false;
  s.breathing_rate_bpm = static_cast<float>(r.breathing_rate_bpm);
  s.alpha = r.breathing.alpha;
  ipc::copy_bounded(s.breathing_type, breathing_type_name(r.breathing.type));
  return s;
}

}  // namespace respgate
