#pragma once
// The command thread (normal scheduling, not real-time): subscribes to Command (bounded, see
// ipc/qos.hpp), ignores (and counts) other rooms' commands, drops (and counts) what an issuer
// sends beyond its rate limit, validates the rest (commands.hpp), passes valid ones to the
// processing thread through CommandChannel (a disarm on a ring of its own, ahead of everything
// else) and wakes it, and answers each with a CommandAck once processing has applied or refused it.
// It never sleeps and never waits on one issuer: an ack whose issuer's ack reader is not
// matched yet waits in a queue (at most kAckReaderWait) while the loop goes on. Logs every
// command it takes and its outcome; rate-limited commands only as a periodic summary.
#include <stop_token>
#include <string>
#include <vector>

#include "daemon/respgated/command_record.hpp"
#include "daemon/respgated/commands.hpp"
#include "daemon/respgated/shared_state.hpp"
#include "ipc/participant.hpp"

namespace respgate {

struct CommandLoopOptions {
  CommandContext context;
  GateStateSnapshot initial_state;  // reported for commands refused before any was applied
  // Commands refused before processing (validation, busy), for the session file; null: not
  // recorded.
  CommandRecordRing* records = nullptr;
};

void run_commands(std::stop_token stop, ipc::Participant& participant, CommandChannel& channel, SharedState& state,
                  const CommandLoopOptions& options);

}  // namespace respgate
