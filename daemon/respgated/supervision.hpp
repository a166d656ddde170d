#pragma once
// Supervision of the daemon's threads. Every long-running thread beats its Heartbeat
// (shared_state.hpp) at the top of its loop; a thread whose newest beat is older than its
// timeout is late. A late thread holds the beam (watchdog: the publisher publishes HOLD itself
// and processing adds the bit to its own decisions) and stops the systemd watchdog pings
// (service.cpp), so that systemd restarts a daemon whose thread stays stuck. Pure computation on
// the heartbeats: no threads, no I/O, no allocation in late().
#include <array>
#include <cstdint>
#include <string>

#include "daemon/respgated/shared_state.hpp"

namespace respgate {

enum class WatchedThread : unsigned { kAcquisition, kProcessing, kPublisher, kCommands, kRecorder, kCouchCheck };
inline constexpr std::size_t kWatchedThreadCount = 6;
using LateMask = unsigned;  // bit (1 << thread) per late thread
inline constexpr LateMask late_bit(WatchedThread t) { return 1u << static_cast<unsigned>(t); }

// How long each thread may go without a beat, and why (each is far above the thread's own
// longest wait, far below what would matter clinically: the beam holds on the first late beat):
// - acquisition: max(10 frame periods, 500 ms). A read blocks at most 2 frame periods; a
//   reopen attempt at most 100 ms (FrameSource::reopen), with beats between attempts.
// - processing: max(10 frame periods, 500 ms). A frame takes well under one period.
// - publisher: 1 s. It waits at most a frame period for a decision (woken by each); a
//   reliable write blocks at most 1 ms.
// - commands: 3 s. It waits 10 ms for commands, and at most 500 ms per acknowledgement for the
//   issuer's reader to match.
// - recorder: 10 s. A write or fdatasync on a busy disk can take seconds; a disk that is
//   slower still is reported by the recorder itself (recording_failed in audit mode).
// - couch re-check: 5 s. It waits at most 500 ms for a snapshot (woken by each); one check takes milliseconds to
//   tens of milliseconds, several times that on a loaded host.
struct WatchTimeouts {
  std::int64_t acquisition_ns = 500'000'000;
  std::int64_t processing_ns = 500'000'000;
  std::int64_t publisher_ns = 1'000'000'000;
  std::int64_t commands_ns = 3'000'000'000;
  std::int64_t recorder_ns = 10'000'000'000;
  std::int64_t couch_check_ns = 5'000'000'000;
};
WatchTimeouts watch_timeouts(std::int64_t frame_period_ns);

class ThreadSupervisor {
 public:
  // Supervises t from now on (before the thread starts: its heartbeat must have been beaten).
  void watch(WatchedThread t, const Heartbeat& beat, std::int64_t timeout_ns);
  // The supervised threads (not in except) that are late at now_ns.
  [[nodiscard]] LateMask late(std::int64_t now_ns, LateMask except = 0) const;
  [[nodiscard]] std::int64_t timeout_ns(WatchedThread t) const;
  [[nodiscard]] bool watched(WatchedThread t) const;

  static const char* name(WatchedThread t);
  // "publisher, commands" (names of the threads in the mask, in thread order).
  static std::string describe(LateMask mask);

 private:
  struct Entry {
    const Heartbeat* beat = nullptr;  // null: not supervised (the thread does not run)
    std::int64_t timeout_ns = 0;
  };
  std::array<Entry, kWatchedThreadCount> entries_{};
};

}  // namespace respgate
