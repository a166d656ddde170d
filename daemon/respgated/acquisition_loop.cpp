#include "daemon/respgated/acquisition_loop.hpp"

#include <algorithm>

#include "daemon/respgated/realtime.hpp"
#include "drivers/clock.hpp"

namespace respgate {

namespace {

constexpr std::int64_t kFreeSlotWait_ns = 10'000'000;  // far below the acquisition's heartbeat timeout

// The lost-source state of the acquisition thread: when the source was declared lost, when
// to try the next reopen, and whether the source is open (worth reading) meanwhile.
class SourceRecovery {
 public:
  SourceRecovery(FrameSource& source, SharedState& state, const AcquisitionOptions& options)
      : source_(source), state_(state), options_(options), backoff_ns_(options.reopen_backoff_min_ns) {}

  [[nodiscard]] bool lost() const { return lost_; }
  [[nodiscard]] bool readable() const { return !lost_ || open_; }

  void frame_arrived(std::int64_t now_ns) {
    last_frame_ns_ = now_ns;
    state_.last_frame_ns.store(now_ns, std::memory_order_relaxed);
    if (!lost_) return;
    lost_ = false;
    backoff_ns_ = options_.reopen_backoff_min_ns;
    state_.source_lost.store(false, std::memory_order_relaxed);
  }

  // After a read that brought no frame.
  void no_frame(std::int64_t now_ns, bool fault) {
    if (lost_ || !options_.reopen || now_ns - last_frame_ns_ <= options_.lost_after_ns) return;
    lost_ = true;
    open_ = false;
    next_attempt_ns_ = now_ns;
    state_.source_fault.store(true, std::memory_order_relaxed);  // camera_fault until a frame comes
    state_.source_lost_by_fault.store(fault, std::memory_order_relaxed);
    state_.source_lost.store(true, std::memory_order_relaxed);
  }

  // While lost: a reopen attempt when one is due, else a short sleep (the caller beats).
  void step(std::int64_t now_ns) {
    if (now_ns < next_attempt_ns_) {
      if (!open_) sleep_for_ns(std::min<std::int64_t>(next_attempt_ns_ - now_ns, kSleepSlice_ns));
      return;
    }
    state_.source_reopens.fetch_add(1, std::memory_order_relaxed);
    open_ = source_.reopen();
    if (!open_) state_.source_reopen_failures.fetch_add(1, std::memory_order_relaxed);
    next_attempt_ns_ = monotonic_ns() + backoff_ns_;
    backoff_ns_ = std::min(2 * backoff_ns_, options_.reopen_backoff_max_ns);
  }

  void start(std::int64_t now_ns) { frame_arrived(now_ns); }

 private:
  static constexpr std::int64_t kSleepSlice_ns = 20'000'000;  // beats between reopen attempts
  FrameSource& source_;
  SharedState& state_;
  const AcquisitionOptions& options_;
  std::int64_t last_frame_ns_ = 0;
  std::int64_t next_attempt_ns_ = 0;
  std::int64_t backoff_ns_;
  bool lost_ = false;
  bool open_ = true;
};

}  // namespace

void run_acquisition(std::stop_token stop, FrameSource& source, DaemonFramePool& pool, SharedState& state,
                     const AcquisitionOptions& options) {
  name_this_thread("rg-acquire");
  if (options.realtime) state.realtime_acquisition = make_this_thread_realtime(options.rt_priority);

  // Where a frame goes when processing holds every slot (allocated here, before steady state).
  Frame spare;
  spare.resize(source.intrinsics().width, source.intrinsics().height);

  SourceRecovery recovery(source, state, options);
  recovery.start(monotonic_ns());  // the source has until lost_after to deliver its first frame
  DaemonFramePool::Index slot = 0;
  bool have_slot = false;
  const std::chrono::nanoseconds timeout(options.read_timeout_ns);
  std::stop_callback wake_on_stop(stop, [&] { state.acquisition_wakeup.notify(); });
  while (!stop.stop_requested()) {
    const std::uint32_t seen = state.acquisition_wakeup.epoch();
    const std::int64_t now = monotonic_ns();
    state.acquisition.beat(now);
    if (recovery.lost()) {
      recovery.step(now);
      if (!recovery.readable()) continue;
    }
    if (!have_slot) have_slot = pool.acquire_free(slot);
    // A recorded session waits for processing instead of losing frames; processing wakes it
    // when it releases a slot (bounded: the loop beats meanwhile).
    if (!have_slot && options.wait_for_free_slot) {
      state.acquisition_wakeup.wait_for(seen, kFreeSlotWait_ns);
      continue;
    }
    Frame& target = have_slot ? pool.frame(slot) : spare;
    switch (source.read(target, timeout)) {
      case ReadStatus::kFrame:
        recovery.frame_arrived(monotonic_ns());
        state.source_fault.store(false, std::memory_order_relaxed);
        state.frames_received.fetch_add(1, std::memory_order_relaxed);
        if (have_slot && pool.publish_filled(slot)) {
          have_slot = false;
          state.processing_wakeup.notify();
        } else {
          state.frames_dropped.fetch_add(1, std::memory_order_relaxed);
        }
        break;
      case ReadStatus::kTimeout:
        state.source_timeouts.fetch_add(1, std::memory_order_relaxed);
        recovery.no_frame(monotonic_ns(), false);
        break;
      case ReadStatus::kFault:
        state.source_fault.store(true, std::memory_order_relaxed);
        state.source_faults.fetch_add(1, std::memory_order_relaxed);
        recovery.no_frame(monotonic_ns(), true);
        sleep_for_ns(options.read_timeout_ns / 10);  // a failing source must not spin
        break;
      case ReadStatus::kEnd: state.source_ended.store(true, std::memory_order_relaxed); return;
    }
  }
}

}  // namespace respgate
