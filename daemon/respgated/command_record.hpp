#pragma once
// One command and its answer, as the session file records it (an EVENT of kind "command",
// command_record_json()). Fixed size and trivially copyable: the processing thread fills one
// for every command it applies or refuses and hands it to the recorder on a ring, without
// allocating; the command thread does the same for the commands it refuses itself. The
// recorder writes the JSON.
#include <cstdint>
#include <string>
#include <vector>

#include "core/rt/spsc_ring.hpp"
#include "daemon/respgated/commands.hpp"

namespace respgate {

struct CommandRecord {
  char issuer[kIssuerCapacity] = {};
  std::uint64_t command_id = 0;
  char kind[32] = {};  // the wire kind as received
  double lower = 0.0, upper = 0.0;
  char region[32] = {};  // set_surrogate: as received
  char quantity[16] = {};
  bool accepted = false;
  // Refused by processing: why (the text is made from these by the recorder); refused by the
  // command thread: the reason itself.
  ApplyRefusal refusal = ApplyRefusal::kNone;
  WindowLimit limit = WindowLimit::kNone;
  char reason[128] = {};
  GateCommand command;  // as applied (processing only)
  bool by_processing = false;
  // The frame before which processing applied it (by_processing; none when no frame followed).
  bool has_before_seq = false;
  std::uint64_t before_seq = 0;
  std::int64_t t_ns = 0;    // monotonic: when it was applied or refused
  GateStateSnapshot state;  // the gate after it
  bool replayed = false;    // re-applied from a recorded session (respgated --replay)
};

using CommandRecordRing = SpscRing<CommandRecord, 64>;

// The record of a command processing applied or refused (before_seq is set later, when the
// next frame is taken). No allocation.
CommandRecord processing_record(const GateCommand& command, const CommandOutcome& outcome, std::int64_t t_ns);

// The EVENT's JSON: {"kind":"command","issuer":..,"command_id":..,"command":"set_amplitude_window",
// "lower":..,"upper":..,"region":..,"quantity":..,"accepted":..,"reason":..,"before_seq":..,
// "state":{...}}.
std::string command_record_json(const CommandRecord& r, const std::vector<std::string>& region_names,
                                const WindowLimits& limits);

}  // namespace respgate
