#pragma once
// Operator commands, from the DDS sample to the gate and back.
//
//   DDS Command -> command thread: room filter, per-issuer rate limit, validate_command()
//   (everything that can be judged without the live gate: kind, numbers, ranges, names,
//   duplicate ids) -> [urgent ring: disarm] / [command ring: the rest] -> processing thread,
//   between frames, the urgent ring first: apply_gate_command() (the rules that need the live
//   state: parameters only while disarmed, the clinical window limits)
//   -> [outcome ring] -> command thread: log, CommandAck;
//   -> [command record ring] -> recorder: an EVENT "command" in the session file.
// A refused command changes nothing. The rings carry plain fixed-size data: the processing
// side neither allocates nor logs; reasons are turned into text by the command thread and
// the recorder (command_refusal_reason()).
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/gating/gate.hpp"
#include "core/gating/window_limits.hpp"
#include "core/rt/spsc_ring.hpp"
#include "respgate.h"

namespace respgate {

class Pipeline;

enum class CommandKind : std::uint8_t {
  kArm,
  kDisarm,
  kSetAmplitudeWindow,
  kSetPhaseWindow,
  kSetSurrogate,
  kResetBaseline,
  kSetBreathHoldWindow,
  kSetBreathHoldReference
};

// The wire name ("arm", "set_amplitude_window", ...).
const char* command_kind_name(CommandKind kind);
// The kind of a wire name; false when it is none.
bool command_kind_from_name(std::string_view name, CommandKind& kind);
const char* gate_mode_name(GateMode mode);           // "amplitude", "phase", "breath_hold"
const char* gating_quantity_name(GatingQuantity q);  // "displacement_mm", "volume_ml"

inline constexpr std::size_t kIssuerCapacity = 64;  // Command.issuer: string<63>

// A validated command, as the processing thread applies it.
struct GateCommand {
  std::uint64_t token = 0;     // chosen by the command thread, echoed in the outcome
  std::int64_t queued_ns = 0;  // monotonic; processing refuses commands older than kCommandExpiry_ns
  CommandKind kind = CommandKind::kArm;
  // Window edges; set_breath_hold_reference: the clinical bounds of the band the reference hold
  // may set (prepare_gate_command() fills them from the limits for the live surrogate).
  double lower = 0.0, upper = 0.0;
  int region_index = 0;
  GatingQuantity quantity = GatingQuantity::kDisplacement;
  // Who sent it, for the session record.
  char issuer[kIssuerCapacity] = {};
  std::uint64_t command_id = 0;
};

// The gate's parameters and arming, as reported in every CommandAck.
struct GateStateSnapshot {
  bool armed = false;
  GateMode mode = GateMode::kAmplitude;
  double window_lower = 0.0, window_upper = 0.0;
  double phase_lower = 0.0, phase_upper = 0.0;
  int region_index = 0;
  GatingQuantity quantity = GatingQuantity::kDisplacement;
  double breath_hold_lower = 0.0, breath_hold_upper = 0.0;  // the breath-hold band
  bool breath_hold_reference_pending = false;
};

enum class ApplyRefusal : std::uint8_t { kNone, kArmed, kOutsideLimits, kInvalidForSession, kExpired };

struct CommandOutcome {
  std::uint64_t token = 0;
  ApplyRefusal refusal = ApplyRefusal::kNone;  // kNone: accepted and applied
  WindowLimit limit = WindowLimit::kNone;      // kOutsideLimits: which one
  GateStateSnapshot state;                     // after the command
};

// The readable reason of a refusal by processing, for the ack and the session record:
// "the gate is armed: disarm first", "window [-1000, 1000]: below the clinical limit
// limits.window_min_mm = -5", ... At most 127 characters (CommandAck.reason).
std::string command_refusal_reason(const GateCommand& command, const CommandOutcome& outcome,
                                   const WindowLimits& limits);

// Deep enough that processing, which empties both between frames, never has to refuse a
// command for want of room while the command thread takes a burst (rate-limited per issuer).
inline constexpr std::size_t kCommandQueueDepth = 256;
inline constexpr std::size_t kUrgentQueueDepth = 64;
using CommandRing = SpscRing<GateCommand, kCommandQueueDepth>;
using UrgentRing = SpscRing<GateCommand, kUrgentQueueDepth>;
using OutcomeRing = SpscRing<CommandOutcome, 2 * kCommandQueueDepth>;
static_assert(OutcomeRing::capacity() >= kCommandQueueDepth + kUrgentQueueDepth);
// Processing refuses (expired) a command that waited longer than this: a late change is
// worse than none, and the issuer has given up waiting by then.
inline constexpr std::int64_t kCommandExpiry_ns = 1'000'000'000;

struct CommandChannel {
  UrgentRing urgent;     // command thread -> processing: disarms, applied before anything else
  CommandRing commands;  // command thread -> processing: everything else
  OutcomeRing outcomes;  // processing -> command thread
};

// What the validation needs to know about the daemon (fixed for its run).
struct CommandContext {
  std::string room_id;
  std::vector<std::string> region_names;  // the layout's regions, in the pipeline's order
  WindowUnit window_unit = WindowUnit::kSignal;
  double hysteresis = 0.0;  // an amplitude window must be wider than twice this
  WindowLimits limits;      // applied by processing (they depend on the live surrogate)
  // Per-issuer rate limit (token bucket): an issuer may send burst commands at once and
  // rate_per_s on average; what is beyond is dropped unanswered and counted.
  double rate_per_s = 10.0;
  double burst = 20.0;
};

// Amplitude window values must lie within +-kMaxWindowMagnitude (a sanity bound before the
// clinical limits, which processing applies for the live surrogate).
inline constexpr double kMaxWindowMagnitude = 1000.0;

// Command ids seen per issuer, to refuse a reused id. Bounded: at most kMaxIds ids per issuer
// (the oldest is forgotten first) and kMaxIssuers issuers (the least recently heard first).
class CommandIdHistory {
 public:
  static constexpr std::size_t kMaxIds = 1024;
  static constexpr std::size_t kMaxIssuers = 256;
  // True when (issuer, id) was new (and is now remembered), false for a duplicate.
  bool insert(const std::string& issuer, std::uint64_t id);

 private:
  struct Issuer {
    std::deque<std::uint64_t> ids;
    std::uint64_t last_heard = 0;
  };
  std::unordered_map<std::string, Issuer> issuers_;
  std::uint64_t clock_ = 0;
};

// Per-issuer token buckets. Bounded: at most kMaxIssuers buckets; when full, the bucket heard
// from least recently is forgotten (an issuer forgotten starts again with a full burst).
class IssuerRateLimiter {
 public:
  static constexpr std::size_t kMaxIssuers = 1024;
  IssuerRateLimiter(double rate_per_s, double burst) : rate_per_s_(rate_per_s), burst_(burst) {}
  // True when this issuer may send a command now (and it is counted), false to drop it.
  bool allow(const std::string& issuer, std::int64_t now_ns);
  [[nodiscard]] std::size_t issuers() const { return buckets_.size(); }

 private:
  struct Bucket {
    double tokens = 0.0;
    std::int64_t last_ns = 0;
  };
  double rate_per_s_, burst_;
  std::unordered_map<std::string, Bucket> buckets_;
};

struct Validation {
  bool valid = false;
  GateCommand command;  // when valid (token and queued_ns are left to the caller)
  std::string reason;   // when not: readable, fits CommandAck.reason (127 characters)
};

// Everything that can be judged without the live gate state. The room is not checked here
// (commands of other rooms are ignored before, silently). The id is remembered in history
// whether or not the command is valid: an id is used once.
Validation validate_command(const respgate_v1_Command& c, const CommandContext& context, CommandIdHistory& history);

// One line for the log: `set_amplitude_window [-1, 3]`.
std::string describe_command(const respgate_v1_Command& c);

// Processing thread, between frames. Never allocates, locks or logs. armed: the daemon's armed
// flag (written here only). Parameters (windows, surrogate, baseline) change only while
// disarmed, and windows only within limits. now_ns: monotonic.
CommandOutcome apply_gate_command(Pipeline& pipeline, std::atomic<bool>& armed, const GateCommand& command,
                                  const WindowLimits& limits, std::int64_t now_ns);
// set_breath_hold_reference with the bounds (lower, upper) of the band for the live surrogate;
// any other command unchanged. No allocation.
GateCommand prepare_gate_command(const GateCommand& command, const Pipeline& pipeline, const WindowLimits& limits);
// The change itself, without any check: also what a replay uses to re-apply a command that
// the recorded session accepted. False when the pipeline refused the values.
bool change_gate(Pipeline& pipeline, std::atomic<bool>& armed, const GateCommand& command);
GateStateSnapshot snapshot_gate_state(const Pipeline& pipeline, bool armed);

}  // namespace respgate
