#pragma once
// The DDS participant of a respgatectl subcommand: the room's partition (ipc/partition.hpp),
// so that a console identity's grant for that room covers it, and one line on stderr saying
// whether it runs with DDS Security and as whom (stdout stays the command's answer).
#include "command.hpp"
#include "ipc/participant.hpp"
#include "ipc/security.hpp"

#include <cstdio>

namespace respgate::ctl {

inline ipc::Participant open_participant(const GlobalOptions& globals) {
  ipc::Participant participant(ipc::Partition::room(globals.room), globals.domain);
  const ipc::SecurityState security = ipc::security_state(participant);
  const ipc::SecurityVerdict verdict = ipc::judge_security(security, false, false);
  std::fprintf(stderr, "respgatectl: %s\n",
               ipc::security_message(verdict, security, participant.partition(), "").c_str());
  return participant;
}

}  // namespace respgate::ctl
