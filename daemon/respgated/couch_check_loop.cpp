#include "daemon/respgated/couch_check_loop.hpp"

#include <spdlog/spdlog.h>

#include "daemon/respgated/clock.hpp"
#include "daemon/respgated/realtime.hpp"

namespace respgate {

void run_couch_check(CouchMonitor& monitor, SnapshotPool& snapshots, SharedState& state) {
  name_this_thread("rg-couch");
  bool reported_moved = false;
  while (state.running.load(std::memory_order_relaxed)) {
    state.couch_check.beat(monotonic_ns());  // supervision.hpp
    SnapshotPool::Index slot = 0;
    if (!snapshots.take_filled(slot)) {
      sleep_for_ns(50'000'000);
      continue;
    }
    if (state.session_couch_ready.load(std::memory_order_acquire)) {
      const CouchCheck c = monitor.check(snapshots.frame(slot), state.session_couch);
      state.couch_moved.store(c.moved, std::memory_order_relaxed);
      state.couch_checks.fetch_add(1, std::memory_order_relaxed);
      if (c.moved != reported_moved) {
        if (c.moved && !c.found)
          spdlog::error("couch re-check: no couch found; holding the beam (couch_moved)");
        else if (c.moved)
          spdlog::error("couch re-check: couch moved by {:.1f} mm, tilted by {:.2f} deg; holding the beam (couch_moved)",
                        c.shift_mm, c.tilt_deg);
        else
          spdlog::info("couch re-check: couch back in place ({:.1f} mm, {:.2f} deg)", c.shift_mm, c.tilt_deg);
        reported_moved = c.moved;
      }
    }
    snapshots.release(slot);
  }
}

}  // namespace respgate
