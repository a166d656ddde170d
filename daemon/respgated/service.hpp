#pragma once
// The main thread's part while the loops run: it waits for SIGINT/SIGTERM, the --duration,
// the end of the source or a failed loop, and meanwhile talks to systemd: READY once the first
// decision is published, and the watchdog ping, fed only while every loop beats, decisions
// flow and the camera has not been given up (daemon.source_lost_restart_s: then systemd
// restarts the daemon, the last resort; see the unit's comments). It also logs the moments an
// operator wants to see once: real-time scheduling refused, couch and patient found.
#include <csignal>
#include <cstdint>

#include "daemon/respgated/config.hpp"
#include "daemon/respgated/daemon.hpp"

namespace respgate {

struct ServiceOptions {
  double duration_s = 0.0;           // 0: until a signal
  bool realtime = false;             // SCHED_FIFO was asked for (daemon.realtime)
  std::int64_t lost_restart_ns = 0;  // 0: never give the camera up
};

enum class StopCause { kSignal, kDuration, kSourceEnded, kLoopFailed };

// Returns why it stopped; signals must be blocked in every thread (main blocks them first).
StopCause serve(GatingDaemon& daemon, const sigset_t& signals, const ServiceOptions& options);

}  // namespace respgate
