#pragma once
// The couch re-check loop (normal priority): takes the frame copies that processing hands
// over now and then (and wakes it for) (the pipeline's calibrated and filtered frame, as the session's couch was
// detected on), detects the couch again (core/scene/couch_monitor.hpp, milliseconds of work) and
// raises or clears SharedState::couch_moved by CouchRecheckRule, which processing turns into
// the couch_moved hold reason. Off the real-time path by construction. Every verdict is
// logged at debug level with its numbers; changes of the hold at info / error.
#include <stop_token>

#include "core/scene/couch_monitor.hpp"
#include "daemon/respgated/shared_state.hpp"

namespace respgate {

void run_couch_check(std::stop_token stop, CouchMonitor& monitor, SnapshotPool& snapshots, SharedState& state,
                     int misses_to_hold);

}  // namespace respgate
