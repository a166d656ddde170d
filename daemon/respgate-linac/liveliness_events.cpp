#include "liveliness_events.hpp"

#include "ipc/dds_error.hpp"

namespace respgate {

LivelinessEvents::LivelinessEvents() : listener_(dds_create_listener(this)) {
  if (listener_ == nullptr) throw ipc::DdsError("dds_create_listener", DDS_RETCODE_OUT_OF_RESOURCES);  // no memory
  dds_lset_liveliness_changed(listener_, &LivelinessEvents::on_liveliness_changed);
}

LivelinessEvents::~LivelinessEvents() { dds_delete_listener(listener_); }

void LivelinessEvents::on_liveliness_changed(dds_entity_t, const dds_liveliness_changed_status_t status, void* arg) {
  auto* self = static_cast<LivelinessEvents*>(arg);
  // One change per call: alive_count_change is +1 when this writer became alive (new, or alive
  // again), -1 or 0 when it stopped being alive (lease expired, deleted, unmatched).
  const LivelinessEvent e{status.last_publication_handle, status.alive_count_change > 0};
  if (!self->events_.try_push(e)) self->overflow_.store(true, std::memory_order_release);
}

}  // namespace respgate
