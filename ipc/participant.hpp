#pragma once
// A DDS domain participant of one room (or of all rooms, for a monitor). Every reader and
// writer of respgate hangs off one of these: Writer<T> on its publisher, Reader<T> on its
// subscriber, both created with the participant's partition (ipc/partition.hpp), so call
// sites never name a partition themselves.
//
// Domain selection: Participant(partition) / Participant(partition, DDS_DOMAIN_DEFAULT) uses
// the environment variable RESPGATE_DDS_DOMAIN when it is set (a decimal domain id, 0..230),
// otherwise Cyclone's default domain (the one of CYCLONEDDS_URI's <Domain>, or 0). An explicit
// domain id is used as given. This lets several daemons/tests share a host without seeing
// each other.
//
// DDS Security comes from the Cyclone configuration (CYCLONEDDS_URI, scripts/site-pki.sh);
// ipc/security.hpp tells whether a participant runs with it.
#include "ipc/entity.hpp"
#include "ipc/partition.hpp"

#include <dds/dds.h>

namespace respgate::ipc {

// RESPGATE_DDS_DOMAIN if set, else DDS_DOMAIN_DEFAULT. Throws std::invalid_argument when the
// variable is set but is not a domain id (fail loudly rather than join the wrong domain).
dds_domainid_t domain_from_env();

class Participant {
 public:
  explicit Participant(Partition partition, dds_domainid_t domain = DDS_DOMAIN_DEFAULT);
  ~Participant() = default;  // Entity deletes the participant and with it all its children

  Participant(Participant&&) noexcept = default;
  Participant& operator=(Participant&&) noexcept = default;
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t get() const { return entity_.get(); }
  dds_entity_t publisher() const { return publisher_.get(); }
  dds_entity_t subscriber() const { return subscriber_.get(); }
  const Partition& partition() const { return partition_; }

 private:
  Partition partition_;
  // Declaration order: the participant is deleted last (it deletes its children anyway).
  Entity entity_;
  Entity publisher_;
  Entity subscriber_;
};

}  // namespace respgate::ipc
