#pragma once
// The couch re-check thread (normal priority): takes the frame copies that processing hands
// over now and then, detects the couch again (core/couch_monitor.hpp, milliseconds of work)
// and raises or clears SharedState::couch_moved, which processing turns into the couch_moved
// hold reason. Off the real-time path by construction.
#include "core/couch_monitor.hpp"
#include "daemon/respgated/shared_state.hpp"

namespace respgate {

void run_couch_check(CouchMonitor& monitor, SnapshotPool& snapshots, SharedState& state);

}  // namespace respgate
