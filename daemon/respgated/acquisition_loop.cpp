#include "daemon/respgated/acquisition_loop.hpp"

#include "daemon/respgated/clock.hpp"
#include "daemon/respgated/realtime.hpp"

namespace respgate {

void run_acquisition(FrameSource& source, DaemonFramePool& pool, SharedState& state, const AcquisitionOptions& options) {
  name_this_thread("rg-acquire");
  if (options.realtime) state.realtime_acquisition = make_this_thread_realtime(options.rt_priority);

  // Where a frame goes when processing holds every slot (allocated here, before steady state).
  Frame spare;
  spare.resize(source.intrinsics().width, source.intrinsics().height);

  DaemonFramePool::Index slot = 0;
  bool have_slot = false;
  const std::chrono::nanoseconds timeout(options.read_timeout_ns);
  while (state.running.load(std::memory_order_relaxed)) {
    state.acquisition.beat(monotonic_ns());
    if (!have_slot) have_slot = pool.acquire_free(slot);
    // [replay/issue 5] A recorded session waits for processing instead of losing frames.
    if (!have_slot && options.wait_for_free_slot) {
      sleep_for_ns(250'000);
      continue;
    }
    Frame& target = have_slot ? pool.frame(slot) : spare;
    switch (source.read(target, timeout)) {
      case ReadStatus::kFrame:
        state.source_fault.store(false, std::memory_order_relaxed);
        state.frames_received.fetch_add(1, std::memory_order_relaxed);
        if (have_slot && pool.publish_filled(slot)) {
          have_slot = false;
        } else {
          state.frames_dropped.fetch_add(1, std::memory_order_relaxed);
        }
        break;
      case ReadStatus::kTimeout:
        state.source_timeouts.fetch_add(1, std::memory_order_relaxed);
        break;
      case ReadStatus::kFault:
        state.source_fault.store(true, std::memory_order_relaxed);
        state.source_faults.fetch_add(1, std::memory_order_relaxed);
        sleep_for_ns(options.read_timeout_ns / 10);  // a failing source must not spin
        break;
      case ReadStatus::kEnd:
        state.source_ended.store(true, std::memory_order_relaxed);
        return;
    }
  }
}

}  // namespace respgate
