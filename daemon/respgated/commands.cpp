// Validation (command thread) and application (processing thread).
#include "daemon/respgated/commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "core/pipeline/pipeline.hpp"
#include "ipc/topics.hpp"

namespace respgate {

namespace {

struct KindName {
  CommandKind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {CommandKind::kArm, "arm"},
    {CommandKind::kDisarm, "disarm"},
    {CommandKind::kSetAmplitudeWindow, "set_amplitude_window"},
    {CommandKind::kSetPhaseWindow, "set_phase_window"},
    {CommandKind::kSetSurrogate, "set_surrogate"},
    {CommandKind::kResetBaseline, "reset_baseline"},
    {CommandKind::kSetBreathHoldWindow, "set_breath_hold_window"},
    {CommandKind::kSetBreathHoldReference, "set_breath_hold_reference"},
};

std::string show(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string quoted(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) out += (ch >= 0x20 && ch < 0x7f) ? ch : '?';  // never echo control bytes
  return out + "\"";
}

// An amplitude window: finite, lower < upper, within range, wider than twice the hysteresis.
std::string check_amplitude_window(double lower, double upper, const CommandContext& context) {
  if (!std::isfinite(lower) || !std::isfinite(upper))
    return "window edges must be finite numbers (got NaN or infinity)";
  if (std::abs(lower) > kMaxWindowMagnitude || std::abs(upper) > kMaxWindowMagnitude)
    return "window edges must lie within +-" + show(kMaxWindowMagnitude) + ", got [" + show(lower) + ", " +
           show(upper) + "]";
  if (!(lower < upper)) return "window lower (" + show(lower) + ") must be below upper (" + show(upper) + ")";
  // The gate enters through the window shrunk by the hysteresis at both edges.
  if (context.window_unit == WindowUnit::kSignal && upper - lower <= 2.0 * context.hysteresis)
    return "window [" + show(lower) + ", " + show(upper) + "] is not wider than twice the hysteresis (" +
           show(context.hysteresis) + "): the beam could never enter";
  return {};
}

std::string check_breath_hold_window(double lower, double upper) {
  if (!std::isfinite(lower) || !std::isfinite(upper))
    return "breath-hold band edges must be finite numbers (got NaN or infinity)";
  if (std::abs(lower) > kMaxWindowMagnitude * 10.0 || std::abs(upper) > kMaxWindowMagnitude * 10.0)
    return "breath-hold band edges must lie within +-" + show(kMaxWindowMagnitude * 10.0) + ", got [" + show(lower) +
           ", " + show(upper) + "]";
  if (!(lower < upper)) return "band lower (" + show(lower) + ") must be below upper (" + show(upper) + ")";
  return {};
}

std::string check_phase_window(double lower, double upper) {
  if (!std::isfinite(lower) || !std::isfinite(upper))
    return "phase window edges must be finite numbers (got NaN or infinity)";
  if (lower < 0.0 || lower > 1.0 || upper < 0.0 || upper > 1.0)
    return "phase window edges must lie in 0..1, got [" + show(lower) + ", " + show(upper) + "]";
  if (lower == upper) return "phase window is empty (lower == upper == " + show(lower) + ")";
  return {};  // lower > upper: a window across end of inhale, as in the configuration
}

}  // namespace

const char* command_kind_name(CommandKind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k.name;
  return "?";
}

bool command_kind_from_name(std::string_view name, CommandKind& kind) {
  for (const auto& k : kKinds)
    if (name == k.name) {
      kind = k.kind;
      return true;
    }
  return false;
}

const char* gate_mode_name(GateMode mode) {
  switch (mode) {
    case GateMode::kAmplitude: return "amplitude";
    case GateMode::kPhase: return "phase";
    case GateMode::kBreathHold: return "breath_hold";
  }
  return "amplitude";
}

const char* gating_quantity_name(GatingQuantity q) {
  return q == GatingQuantity::kVolume ? "volume_ml" : "displacement_mm";
}

std::string command_refusal_reason(const GateCommand& command, const CommandOutcome& outcome,
                                   const WindowLimits& limits) {
  switch (outcome.refusal) {
    case ApplyRefusal::kNone: return "";
    case ApplyRefusal::kArmed: return "the gate is armed: disarm first";
    case ApplyRefusal::kInvalidForSession: return "not valid for this session's regions";
    case ApplyRefusal::kExpired: return "not applied within 1 s (processing busy); nothing changed";
    case ApplyRefusal::kOutsideLimits: break;
  }
  const std::string limit = describe_window_limit(outcome.limit, limits);
  switch (command.kind) {
    case CommandKind::kSetAmplitudeWindow:
      return "window [" + show(command.lower) + ", " + show(command.upper) + "]: " + limit;
    case CommandKind::kSetPhaseWindow:
      return "phase window [" + show(command.lower) + ", " + show(command.upper) + "]: " + limit;
    case CommandKind::kSetBreathHoldWindow:
      return "breath-hold band [" + show(command.lower) + ", " + show(command.upper) + "]: " + limit;
    case CommandKind::kSetSurrogate:
      if (outcome.state.mode == GateMode::kBreathHold)
        return "the breath-hold band [" + show(outcome.state.breath_hold_lower) + ", " +
               show(outcome.state.breath_hold_upper) + "] is " + limit + " for " +
               gating_quantity_name(command.quantity) + ": set a band within it first";
      return "the window [" + show(outcome.state.window_lower) + ", " + show(outcome.state.window_upper) + "] is " +
             limit + " for " + gating_quantity_name(command.quantity) + ": set a window within it first";
    default: return limit;
  }
}

bool IssuerRateLimiter::allow(const std::string& issuer, std::int64_t now_ns) {
  auto it = buckets_.find(issuer);
  if (it == buckets_.end()) {
    if (buckets_.size() >= kMaxIssuers) {
      auto oldest = buckets_.begin();
      for (auto i = buckets_.begin(); i != buckets_.end(); ++i)
        if (i->second.last_ns < oldest->second.last_ns) oldest = i;
      buckets_.erase(oldest);
    }
    it = buckets_.emplace(issuer, Bucket{burst_, now_ns}).first;
  }
  Bucket& b = it->second;
  b.tokens = std::min(burst_, b.tokens + static_cast<double>(now_ns - b.last_ns) * 1e-9 * rate_per_s_);
  b.last_ns = now_ns;
  if (b.tokens < 1.0) return false;
  b.tokens -= 1.0;
  return true;
}

bool CommandIdHistory::insert(const std::string& issuer, std::uint64_t id) {
  ++clock_;
  auto it = issuers_.find(issuer);
  if (it == issuers_.end()) {
    if (issuers_.size() >= kMaxIssuers) {
      auto oldest = issuers_.begin();
      for (auto i = issuers_.begin(); i != issuers_.end(); ++i)
        if (i->second.last_heard < oldest->second.last_heard) oldest = i;
      issuers_.erase(oldest);
    }
    it = issuers_.emplace(issuer, Issuer{}).first;
  }
  Issuer& entry = it->second;
  entry.last_heard = clock_;
  for (const std::uint64_t seen : entry.ids)
    if (seen == id) return false;
  if (entry.ids.size() >= kMaxIds) entry.ids.pop_front();
  entry.ids.push_back(id);
  return true;
}

std::string describe_command(const respgate_v1_Command& c) {
  const std::string kind(ipc::bounded_view(c.kind));
  if (kind == "set_amplitude_window" || kind == "set_phase_window" || kind == "set_breath_hold_window")
    return kind + " [" + show(c.lower) + ", " + show(c.upper) + "]";
  if (kind == "set_surrogate")
    return kind + " " + quoted(ipc::bounded_view(c.region)) + " " + quoted(ipc::bounded_view(c.quantity));
  return quoted(kind).substr(1, kind.size());  // the kind itself, control bytes masked
}

namespace {
// Well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF). The issuer
// goes into acks, logs and the session's JSON records, which must stay valid text.
struct Utf8Lead {
  std::size_t continuation_bytes;
  std::uint32_t bits;
  std::uint32_t least;  // the smallest code point of this length (shorter is an overlong form)
};
bool utf8_lead(unsigned char c, Utf8Lead& lead) {
  if ((c & 0xE0) == 0xC0)
    lead = {1, c & 0x1Fu, 0x80};
  else if ((c & 0xF0) == 0xE0)
    lead = {2, c & 0x0Fu, 0x800};
  else if ((c & 0xF8) == 0xF0)
    lead = {3, c & 0x07u, 0x10000};
  else
    return false;
  return true;
}
bool is_utf8(std::string_view text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const auto* const end = p + text.size();
  while (p < end) {
    if (*p < 0x80) {
      ++p;
      continue;
    }
    Utf8Lead lead{};
    if (!utf8_lead(*p, lead) || static_cast<std::size_t>(end - p) <= lead.continuation_bytes) return false;
    std::uint32_t code = lead.bits;
    for (std::size_t i = 1; i <= lead.continuation_bytes; ++i) {
      if ((p[i] & 0xC0) != 0x80) return false;
      code = (code << 6) | (p[i] & 0x3Fu);
    }
    if (code < lead.least || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    p += lead.continuation_bytes + 1;
  }
  return true;
}
}  // namespace

Validation validate_command(const respgate_v1_Command& c, const CommandContext& context, CommandIdHistory& history) {
  Validation v;
  const std::string issuer(ipc::bounded_view(c.issuer));
  if (issuer.empty()) {
    v.reason = "issuer is empty: every command must name its issuer";
    return v;
  }
  if (!is_utf8(issuer)) {
    v.reason = "issuer is not valid UTF-8 text";
    return v;
  }
  if (!history.insert(issuer, c.command_id)) {
    v.reason = "duplicate command_id " + std::to_string(c.command_id) + " from this issuer: ignored";
    return v;
  }
  const std::string_view kind = ipc::bounded_view(c.kind);
  if (!command_kind_from_name(kind, v.command.kind)) {
    v.reason = "unknown command kind " + quoted(kind.substr(0, 31)) +
               " (one of COMMAND_* in idl/respgate.idl: arm, disarm, set_amplitude_window, ...)";
    return v;
  }
  switch (v.command.kind) {
    case CommandKind::kArm:
    case CommandKind::kDisarm:
    case CommandKind::kResetBaseline:
    case CommandKind::kSetBreathHoldReference: break;
    case CommandKind::kSetBreathHoldWindow: v.reason = check_breath_hold_window(c.lower, c.upper); break;
    case CommandKind::kSetAmplitudeWindow: v.reason = check_amplitude_window(c.lower, c.upper, context); break;
    case CommandKind::kSetPhaseWindow: v.reason = check_phase_window(c.lower, c.upper); break;
    case CommandKind::kSetSurrogate: {
      const std::string_view region = ipc::bounded_view(c.region), quantity = ipc::bounded_view(c.quantity);
      int index = -1;
      for (std::size_t i = 0; i < context.region_names.size(); ++i)
        if (context.region_names[i] == region) index = static_cast<int>(i);
      if (index < 0) {
        std::string list;
        for (const auto& n : context.region_names) list += (list.empty() ? "" : ", ") + n;
        v.reason = "unknown region " + quoted(region) + " (regions: " + list + ")";
      } else if (quantity != "displacement_mm" && quantity != "volume_ml") {
        v.reason = "unknown quantity " + quoted(quantity) + " (displacement_mm or volume_ml)";
      } else {
        v.command.region_index = index;
        v.command.quantity = quantity == "volume_ml" ? GatingQuantity::kVolume : GatingQuantity::kDisplacement;
      }
      break;
    }
  }
  if (!v.reason.empty()) return v;
  v.command.lower = c.lower;
  v.command.upper = c.upper;
  ipc::copy_bounded(v.command.issuer, issuer);
  v.command.command_id = c.command_id;
  v.valid = true;
  return v;
}

GateStateSnapshot snapshot_gate_state(const Pipeline& pipeline, bool armed) {
  const GateConfig& g = pipeline.gate_config();
  GateStateSnapshot s;
  s.armed = armed;
  s.mode = g.mode;
  s.window_lower = g.window_lower;
  s.window_upper = g.window_upper;
  s.phase_lower = g.phase_lower;
  s.phase_upper = g.phase_upper;
  s.region_index = g.region_index;
  s.quantity = g.quantity;
  s.breath_hold_lower = g.breath_hold.lower;
  s.breath_hold_upper = g.breath_hold.upper;
  s.breath_hold_reference_pending = pipeline.breath_hold_reference_pending();
  return s;
}

GateCommand prepare_gate_command(const GateCommand& command, const Pipeline& pipeline, const WindowLimits& limits) {
  GateCommand c = command;
  if (c.kind == CommandKind::kSetBreathHoldReference) {
    const BreathHoldBandBounds b = breath_hold_band_bounds(pipeline.gate_config().quantity, limits);
    c.lower = b.min_lower;
    c.upper = b.max_upper;
  }
  return c;
}

bool change_gate(Pipeline& pipeline, std::atomic<bool>& armed, const GateCommand& command) {
  switch (command.kind) {
    case CommandKind::kArm: armed.store(true, std::memory_order_relaxed); return true;
    case CommandKind::kDisarm: armed.store(false, std::memory_order_relaxed); return true;
    case CommandKind::kSetAmplitudeWindow: return pipeline.set_amplitude_window(command.lower, command.upper);
    case CommandKind::kSetPhaseWindow: return pipeline.set_phase_window(command.lower, command.upper);
    case CommandKind::kSetSurrogate: return pipeline.set_surrogate(command.region_index, command.quantity);
    case CommandKind::kResetBaseline: pipeline.reset_baseline(); return true;
    case CommandKind::kSetBreathHoldWindow: return pipeline.set_breath_hold_window(command.lower, command.upper);
    case CommandKind::kSetBreathHoldReference:
      return pipeline.request_breath_hold_reference(command.lower, command.upper);
  }
  return false;
}

namespace {

// The clinical limits a parameter command must keep, judged on the live gate.
WindowLimit limit_broken(const Pipeline& pipeline, const GateCommand& command, const WindowLimits& limits) {
  const GateConfig& g = pipeline.gate_config();
  switch (command.kind) {
    case CommandKind::kSetAmplitudeWindow:
      return check_amplitude_window_limits(command.lower, command.upper, g.quantity, g.window_unit, limits);
    case CommandKind::kSetPhaseWindow: return check_phase_window_limits(command.lower, command.upper, limits);
    case CommandKind::kSetBreathHoldWindow:
      return check_breath_hold_band_limits(command.lower, command.upper, g.quantity, limits);
    case CommandKind::kSetSurrogate:  // the window (or band) stays: it must suit the new quantity too
      if (g.mode == GateMode::kBreathHold)
        return check_breath_hold_band_limits(g.breath_hold.lower, g.breath_hold.upper, command.quantity, limits);
      return check_amplitude_window_limits(g.window_lower, g.window_upper, command.quantity, g.window_unit, limits);
    default: return WindowLimit::kNone;
  }
}

}  // namespace

CommandOutcome apply_gate_command(Pipeline& pipeline, std::atomic<bool>& armed, const GateCommand& given,
                                  const WindowLimits& limits, std::int64_t now_ns) {
  const GateCommand command = prepare_gate_command(given, pipeline, limits);
  CommandOutcome out;
  out.token = command.token;
  const bool parameter = command.kind != CommandKind::kArm && command.kind != CommandKind::kDisarm;
  // A disarm is never too late; anything else that waited this long is.
  if (command.kind != CommandKind::kDisarm && now_ns - command.queued_ns > kCommandExpiry_ns) {
    out.refusal = ApplyRefusal::kExpired;
  } else if (parameter && armed.load(std::memory_order_relaxed)) {
    out.refusal = ApplyRefusal::kArmed;  // DESIGN.md principle 4: parameters change only while disarmed
  } else if (parameter && (out.limit = limit_broken(pipeline, command, limits)) != WindowLimit::kNone) {
    out.refusal = ApplyRefusal::kOutsideLimits;
  } else if (!change_gate(pipeline, armed, command)) {
    out.refusal = ApplyRefusal::kInvalidForSession;
  }
  out.state = snapshot_gate_state(pipeline, armed.load(std::memory_order_relaxed));
  return out;
}

}  // namespace respgate
