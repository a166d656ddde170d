#pragma once
// The DDS participant of a respgatectl subcommand: the room's partition (ipc/partition.hpp),
// so that a console identity's grant for that room covers it, on the domain of --domain or
// RESPGATE_DDS_DOMAIN, and lines on stderr saying which domain it joined and why, and whether it
// runs with DDS Security and as whom (stdout stays the command's answer).
#include "command.hpp"
#include "ipc/participant.hpp"
#include "ipc/security.hpp"

#include <cstdio>
#include <stdexcept>

namespace respgate::ctl {

inline ipc::Participant open_participant(const GlobalOptions& globals) {
  cli::DomainChoice domain;
  try {
    domain = cli::choose_domain(globals.domain, cli::kDomainNotGiven);
  } catch (const std::invalid_argument& e) {
    throw ConfigurationError(e.what());
  }
  ipc::Participant participant(ipc::Partition::room(globals.room), domain.domain);
  std::fprintf(stderr, "respgatectl: joined %s\n", cli::describe_domain(participant, domain).c_str());
  const ipc::SecurityState security = ipc::security_state(participant);
  const ipc::SecurityVerdict verdict = ipc::judge_security(security, false, false);
  std::fprintf(stderr, "respgatectl: %s\n",
               ipc::security_message(verdict, security, participant.partition(), "").c_str());
  return participant;
}

}  // namespace respgate::ctl
