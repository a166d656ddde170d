#pragma once
// [commands/issue 4] Operator commands, from the DDS sample to the gate and back.
//
//   DDS Command -> command thread: room filter, validate_command() (everything that can be
//   judged without the live beam state: kind, numbers, ranges, names, duplicate ids)
//   -> [CommandRing] -> processing thread, between frames: apply_gate_command() (the rules
//   that need the live state: no parameter change while the beam is enabled)
//   -> [OutcomeRing] -> command thread: log, CommandAck.
// A refused command changes nothing. The two rings carry plain fixed-size data: the
// processing side neither allocates nor logs; reasons are turned into text by the command
// thread.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/gate.hpp"
#include "core/spsc_ring.hpp"
#include "respgate.h"

namespace respgate {

class Pipeline;

enum class CommandKind : std::uint8_t { kArm, kDisarm, kSetAmplitudeWindow, kSetPhaseWindow, kSetSurrogate, kResetBaseline };

// The wire name ("arm", "set_amplitude_window", ...).
const char* command_kind_name(CommandKind kind);
const char* gate_mode_name(GateMode mode);       // "amplitude", "phase"
const char* gating_quantity_name(GatingQuantity q);  // "displacement_mm", "volume_ml"

// A validated command, as the processing thread applies it.
struct GateCommand {
  std::uint64_t token = 0;     // chosen by the command thread, echoed in the outcome
  std::int64_t queued_ns = 0;  // monotonic; processing refuses commands older than kCommandExpiry_ns
  CommandKind kind = CommandKind::kArm;
  double lower = 0.0, upper = 0.0;
  int region_index = 0;
  GatingQuantity quantity = GatingQuantity::kDisplacement;
};

// The gate's parameters and arming, as reported in every CommandAck.
struct GateStateSnapshot {
  bool armed = false;
  GateMode mode = GateMode::kAmplitude;
  double window_lower = 0.0, window_upper = 0.0;
  double phase_lower = 0.0, phase_upper = 0.0;
  int region_index = 0;
  GatingQuantity quantity = GatingQuantity::kDisplacement;
};

enum class ApplyRefusal : std::uint8_t { kNone, kBeamEnabled, kInvalidForSession, kExpired };
const char* apply_refusal_text(ApplyRefusal r);

struct CommandOutcome {
  std::uint64_t token = 0;
  ApplyRefusal refusal = ApplyRefusal::kNone;  // kNone: accepted and applied
  GateStateSnapshot state;                      // after the command
};

inline constexpr std::size_t kCommandQueueDepth = 16;
using CommandRing = SpscRing<GateCommand, kCommandQueueDepth>;
using OutcomeRing = SpscRing<CommandOutcome, kCommandQueueDepth>;
// Processing refuses (expired) a command that waited longer than this: a late change is
// worse than none, and the issuer has given up waiting by then.
inline constexpr std::int64_t kCommandExpiry_ns = 1'000'000'000;

struct CommandChannel {
  CommandRing commands;  // command thread -> processing
  OutcomeRing outcomes;  // processing -> command thread
};

// What the validation needs to know about the daemon (fixed for its run).
struct CommandContext {
  std::string room_id;
  std::vector<std::string> region_names;  // the layout's regions, in the pipeline's order
  WindowUnit window_unit = WindowUnit::kSignal;
  double hysteresis = 0.0;  // an amplitude window must be wider than twice this
};

// Amplitude window values must lie within +-kMaxWindowMagnitude (as gate.window_* in the
// configuration).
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

struct Validation {
  bool valid = false;
  GateCommand command;  // when valid (token and queued_ns are left to the caller)
  std::string reason;   // when not: readable, fits CommandAck.reason (127 characters)
};

// Everything that can be judged without the live beam state. The room is not checked here
// (commands of other rooms are ignored before, silently). The id is remembered in history
// whether or not the command is valid: an id is used once.
Validation validate_command(const respgate_v1_Command& c, const CommandContext& context, CommandIdHistory& history);

// One line for the log: `set_amplitude_window [-1, 3]`.
std::string describe_command(const respgate_v1_Command& c);

// Processing thread, between frames. Never allocates, locks or logs. beam_enabled: the newest
// decision's beam_enable. armed: the daemon's armed flag (written here only). now_ns: monotonic.
CommandOutcome apply_gate_command(Pipeline& pipeline, std::atomic<bool>& armed, bool beam_enabled, const GateCommand& command,
                                  std::int64_t now_ns);
GateStateSnapshot snapshot_gate_state(const Pipeline& pipeline, bool armed);

}  // namespace respgate
