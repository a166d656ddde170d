#pragma once
// Which DDS domain a tool joins, and why. Precedence: the command line (--domain), then
// respgated's configuration key dds.domain_id, then the environment (RESPGATE_DDS_DOMAIN),
// then Cyclone's default (its configuration's <Domain id>, else 0). Every tool that joins DDS
// logs at start the domain it joined and where that came from (describe_domain).
#include <dds/dds.h>

#include "ipc/participant.hpp"

#include <string>

namespace respgate::cli {

inline constexpr int kDomainNotGiven = -1;

struct DomainChoice {
  dds_domainid_t domain = DDS_DOMAIN_DEFAULT;  // DDS_DOMAIN_DEFAULT: Cyclone's default
  std::string origin = "Cyclone's default";    // where the domain id came from
};

// command_line and configured: kDomainNotGiven when absent (both already range-checked).
// Throws std::invalid_argument when RESPGATE_DDS_DOMAIN decides and is not a domain id.
inline DomainChoice choose_domain(int command_line, int configured) {
  if (command_line != kDomainNotGiven) return {static_cast<dds_domainid_t>(command_line), "--domain"};
  if (configured != kDomainNotGiven) return {static_cast<dds_domainid_t>(configured), "dds.domain_id"};
  const dds_domainid_t from_env = ipc::domain_from_env();
  if (from_env != DDS_DOMAIN_DEFAULT) return {from_env, "RESPGATE_DDS_DOMAIN"};
  return {};
}

// "DDS domain 7 (from --domain)": the domain the participant joined, as Cyclone reports it.
inline std::string describe_domain(const ipc::Participant& participant, const DomainChoice& choice) {
  dds_domainid_t joined = 0;
  if (dds_get_domainid(participant.get(), &joined) != DDS_RETCODE_OK)
    return "DDS domain unknown (from " + choice.origin + ")";
  return "DDS domain " + std::to_string(joined) + " (from " + choice.origin + ")";
}

}  // namespace respgate::cli
