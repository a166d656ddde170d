#pragma once
// Per-writer liveliness changes of the decision reader, from Cyclone's listener thread to the
// main loop. The listener sees each change on its own, with the writer it concerns
// (last_publication_handle); polling the reader's status instead collapses the changes between
// two polls into counts for all writers together, so another writer's liveliness could hide
// the loss of the room's own. The listener never blocks: it pushes into a lock-free ring
// (Cyclone calls a reader's listener one at a time: a single producer), and a full ring is
// flagged so the main loop treats every writer as lost (BeamPermit::on_liveliness_unknown).
#include <atomic>
#include <cstdint>

#include <dds/dds.h>

#include "core/rt/spsc_ring.hpp"

namespace respgate {

struct LivelinessEvent {
  std::uint64_t writer = 0;  // publication handle
  bool alive = false;
};

class LivelinessEvents {
 public:
  LivelinessEvents();
  ~LivelinessEvents();
  LivelinessEvents(const LivelinessEvents&) = delete;
  LivelinessEvents& operator=(const LivelinessEvents&) = delete;

  // The listener to create the reader with (Cyclone copies it).
  [[nodiscard]] const dds_listener_t* listener() const { return listener_; }

  // Main loop: calls fn(event) for each change in order; returns true when some were lost.
  template <class F>
  bool drain(F&& fn) {
    LivelinessEvent e;
    while (events_.try_pop(e)) fn(e);
    return overflow_.exchange(false, std::memory_order_acq_rel);
  }

 private:
  static void on_liveliness_changed(dds_entity_t reader, const dds_liveliness_changed_status_t status, void* arg);

  SpscRing<LivelinessEvent, 256> events_;
  std::atomic<bool> overflow_{false};
  dds_listener_t* listener_ = nullptr;
};

}  // namespace respgate
