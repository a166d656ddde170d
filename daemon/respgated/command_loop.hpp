#pragma once
// [commands/issue 4] The command thread (normal scheduling, not real-time): subscribes to
// Command, ignores (and counts) other rooms' commands, validates the rest (commands.hpp),
// passes valid ones to the processing thread through CommandChannel, and answers each with
// a CommandAck once processing has applied or refused it. Logs every command and outcome.
#include <string>
#include <vector>

#include "daemon/respgated/commands.hpp"
#include "daemon/respgated/shared_state.hpp"
#include "ipc/participant.hpp"

namespace respgate {

struct CommandLoopOptions {
  CommandContext context;
  GateStateSnapshot initial_state;  // reported for commands refused before any was applied
};

void run_commands(ipc::Participant& participant, CommandChannel& channel, SharedState& state,
                  const CommandLoopOptions& options);

}  // namespace respgate
