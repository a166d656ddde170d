#include "daemon/respgated/couch_check_loop.hpp"

#include <spdlog/spdlog.h>

#include "daemon/respgated/realtime.hpp"
#include "drivers/clock.hpp"

namespace respgate {

namespace {

constexpr std::int64_t kIdleWait_ns = 500'000'000;  // a tenth of the re-check's heartbeat timeout

void log_verdict(const CouchCheck& c, std::uint64_t seq, const CouchRecheckRule& rule, bool was_holding) {
  if (c.found)
    spdlog::debug("couch re-check frame {}: {} ({:.2f} mm, {:.3f} deg, {} points, rms {:.1f} mm)", seq,
                  c.moved ? "moved" : "in place", c.shift_mm, c.tilt_deg, c.support_points, c.rms_mm);
  else
    spdlog::debug("couch re-check frame {}: no couch found ({} of {} in a row hold)", seq, rule.consecutive_misses(),
                  rule.misses_to_hold());
  if (rule.holding() == was_holding) {
    if (!c.found && !was_holding)
      spdlog::warn("couch re-check: no couch found in frame {} ({} of {} in a row hold the beam)", seq,
                   rule.consecutive_misses(), rule.misses_to_hold());
    return;
  }
  if (rule.holding() && !c.found)
    spdlog::error("couch re-check: no couch found in {} re-checks in a row; holding the beam (couch_moved)",
                  rule.consecutive_misses());
  else if (rule.holding())
    spdlog::error("couch re-check: couch moved by {:.1f} mm, tilted by {:.2f} deg; holding the beam (couch_moved)",
                  c.shift_mm, c.tilt_deg);
  else
    spdlog::info("couch re-check: couch back in place ({:.1f} mm, {:.2f} deg)", c.shift_mm, c.tilt_deg);
}

}  // namespace

void run_couch_check(std::stop_token stop, CouchMonitor& monitor, SnapshotPool& snapshots, SharedState& state,
                     int misses_to_hold) {
  name_this_thread("rg-couch");
  CouchRecheckRule rule(misses_to_hold);
  std::uint64_t checks = 0, not_found = 0, holds = 0;
  std::stop_callback wake_on_stop(stop, [&] { state.couch_check_wakeup.notify(); });
  while (!stop.stop_requested()) {
    const std::uint32_t seen = state.couch_check_wakeup.epoch();
    state.couch_check.beat(monotonic_ns());  // supervision.hpp
    SnapshotPool::Index slot = 0;
    if (!snapshots.take_filled(slot)) {
      state.couch_check_wakeup.wait_for(seen, kIdleWait_ns);
      continue;
    }
    if (state.session_couch_ready.load(std::memory_order_acquire)) {
      const Frame& frame = snapshots.frame(slot);
      const CouchCheck c = monitor.check(frame, state.session_couch);
      const bool was_holding = rule.holding();
      state.couch_moved.store(rule.update(c), std::memory_order_relaxed);
      state.couch_checks.fetch_add(1, std::memory_order_relaxed);
      ++checks;
      not_found += c.found ? 0 : 1;
      holds += rule.holding() && !was_holding ? 1 : 0;
      log_verdict(c, frame.seq, rule, was_holding);
    }
    snapshots.release(slot);
  }
  spdlog::info("couch re-check: {} re-checks, {} found no couch, {} times held (couch_moved)", checks, not_found,
               holds);
}

}  // namespace respgate
