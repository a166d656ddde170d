#pragma once
// The acquisition thread: reads frames from the source into free pool slots and hands them
// to processing. Never allocates, locks or logs; a frame without a free slot is read into a
// spare frame and counted as dropped, so the source is never slowed down.
#include "daemon/respgated/shared_state.hpp"
#include "drivers/frame_source.hpp"

namespace respgate {

struct AcquisitionOptions {
  bool realtime = false;
  int rt_priority = 70;
  std::int64_t read_timeout_ns = 100'000'000;
  // [replay/issue 5] Wait for a free slot instead of reading into the spare (and dropping):
  // for a recorded session, which can wait; never for a camera, which cannot.
  bool wait_for_free_slot = false;
};

void run_acquisition(FrameSource& source, DaemonFramePool& pool, SharedState& state, const AcquisitionOptions& options);

}  // namespace respgate
