#pragma once
// The acquisition loop: reads frames from the source into free pool slots and hands them to
// processing, which it wakes (SharedState::processing_wakeup). Never allocates, locks or
// logs; a frame without a free slot is read into a spare frame and counted as dropped, so
// the source is never slowed down. Returns when stop is requested (within one read timeout)
// or the source ends.
//
// A lost source: no frame for lost_after (every read failed or timed out). It is marked lost
// (state.source_lost; processing holds camera_fault, the publisher reports it) and reopened
// (FrameSource::reopen) at once, then after 100 ms, 200 ms, ... doubling up to 2 s between
// attempts, for as long as it stays lost; the thread beats between attempts. After a failed
// reopen it is not read until the next attempt; after a successful one it is read, and the
// first frame ends the loss (the backoff starts again from the shortest delay). The long gap
// is a stall for processing (no_fresh_frame meanwhile; the gate re-qualifies after it).
#include <stop_token>

#include "daemon/respgated/shared_state.hpp"
#include "drivers/frame_source.hpp"

namespace respgate {

struct AcquisitionOptions {
  bool realtime = false;
  int rt_priority = 70;
  std::int64_t read_timeout_ns = 100'000'000;
  // Wait for a free slot instead of reading into the spare (and dropping): for a recorded
  // session, which can wait; never for a camera, which cannot. Processing wakes the wait.
  bool wait_for_free_slot = false;
  // Reopen a lost source (not for a replay: its gaps are the file's, and it cannot reopen).
  bool reopen = true;
  std::int64_t lost_after_ns = 500'000'000;
  std::int64_t reopen_backoff_min_ns = 100'000'000;
  std::int64_t reopen_backoff_max_ns = 2'000'000'000;
};

void run_acquisition(std::stop_token stop, FrameSource& source, DaemonFramePool& pool, SharedState& state,
                     const AcquisitionOptions& options);

}  // namespace respgate
