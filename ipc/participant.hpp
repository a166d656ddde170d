#pragma once
// A DDS domain participant. Every reader and writer of respgate hangs off one of these.
//
// Domain selection: Participant() / Participant(DDS_DOMAIN_DEFAULT) uses the environment
// variable RESPGATE_DDS_DOMAIN when it is set (a decimal domain id, 0..230), otherwise
// Cyclone's default domain (the one of CYCLONEDDS_URI's <Domain>, or 0). An explicit domain id
// is used as given. This lets several daemons/tests share a host without seeing each other.
#include "ipc/entity.hpp"

#include <dds/dds.h>

namespace respgate::ipc {

// RESPGATE_DDS_DOMAIN if set, else DDS_DOMAIN_DEFAULT. Throws std::invalid_argument when the
// variable is set but is not a domain id (fail loudly rather than join the wrong domain).
dds_domainid_t domain_from_env();

class Participant {
 public:
  explicit Participant(dds_domainid_t domain = DDS_DOMAIN_DEFAULT);
  ~Participant() = default;  // Entity deletes the participant and with it all its children

  Participant(Participant&&) noexcept = default;
  Participant& operator=(Participant&&) noexcept = default;
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

}  // namespace respgate::ipc
