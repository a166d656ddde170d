#include "daemon/respgated/command_record.hpp"

#include <nlohmann/json.hpp>

namespace respgate {

namespace {

template <std::size_t N>
void copy_text(char (&dst)[N], const char* src) {
  std::size_t i = 0;
  for (; i + 1 < N && src[i] != '\0'; ++i) dst[i] = src[i];
  dst[i] = '\0';
}

std::string region_name(int index, const std::vector<std::string>& names) {
  return index >= 0 && static_cast<std::size_t>(index) < names.size() ? names[static_cast<std::size_t>(index)] : "";
}

}  // namespace

CommandRecord processing_record(const GateCommand& command, const CommandOutcome& outcome, std::int64_t t_ns) {
  CommandRecord r;
  copy_text(r.issuer, command.issuer);
  r.command_id = command.command_id;
  copy_text(r.kind, command_kind_name(command.kind));
  r.lower = command.lower;
  r.upper = command.upper;
  copy_text(r.quantity, gating_quantity_name(command.quantity));
  r.accepted = outcome.refusal == ApplyRefusal::kNone;
  r.refusal = outcome.refusal;
  r.limit = outcome.limit;
  r.command = command;
  r.by_processing = true;
  r.t_ns = t_ns;
  r.state = outcome.state;
  return r;
}

std::string command_record_json(const CommandRecord& r, const std::vector<std::string>& region_names,
                                const WindowLimits& limits) {
  nlohmann::ordered_json j;
  j["kind"] = "command";
  j["issuer"] = std::string(r.issuer);
  j["command_id"] = r.command_id;
  j["command"] = std::string(r.kind);
  const std::string kind = r.kind;
  if (kind == "set_amplitude_window" || kind == "set_phase_window" || kind == "set_breath_hold_window" ||
      (kind == "set_breath_hold_reference" && r.by_processing)) {
    j["lower"] = r.lower;
    j["upper"] = r.upper;
  } else if (kind == "set_surrogate") {
    j["region"] = r.by_processing ? region_name(r.command.region_index, region_names) : std::string(r.region);
    j["quantity"] = std::string(r.quantity);
  }
  j["accepted"] = r.accepted;
  if (r.by_processing) {
    CommandOutcome o;
    o.refusal = r.refusal;
    o.limit = r.limit;
    o.state = r.state;
    j["reason"] = command_refusal_reason(r.command, o, limits);
  } else {
    j["reason"] = std::string(r.reason);
  }
  // The frame before which processing applied it; null: refused before processing, or no
  // frame came after it.
  if (r.by_processing && r.has_before_seq)
    j["before_seq"] = r.before_seq;
  else
    j["before_seq"] = nullptr;
  j["applied_ns"] = r.t_ns;
  if (r.replayed) j["replayed"] = true;
  nlohmann::ordered_json s;
  s["armed"] = r.state.armed;
  s["mode"] = gate_mode_name(r.state.mode);
  s["window_lower"] = r.state.window_lower;
  s["window_upper"] = r.state.window_upper;
  s["phase_lower"] = r.state.phase_lower;
  s["phase_upper"] = r.state.phase_upper;
  s["gating_region"] = region_name(r.state.region_index, region_names);
  s["gating_quantity"] = gating_quantity_name(r.state.quantity);
  s["breath_hold_lower"] = r.state.breath_hold_lower;
  s["breath_hold_upper"] = r.state.breath_hold_upper;
  s["breath_hold_reference_pending"] = r.state.breath_hold_reference_pending;
  j["state"] = std::move(s);
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace respgate
