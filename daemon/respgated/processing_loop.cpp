#include "daemon/respgated/processing_loop.hpp"

#include "core/stall_detector.hpp"
#include "daemon/respgated/clock.hpp"
#include "daemon/respgated/realtime.hpp"

namespace respgate {

void run_processing(Pipeline& pipeline, DaemonFramePool& pool, ResultRing& results, TimingRing& timings,
                    SnapshotPool& snapshots, CommandChannel& commands, SharedState& state,
                    const ProcessingOptions& options) {
  name_this_thread("rg-process");
  if (options.realtime) state.realtime_processing = make_this_thread_realtime(options.rt_priority);

  const auto timeout_ns = static_cast<std::int64_t>(options.frame_timeout_periods * static_cast<double>(options.frame_period_ns));
  std::int64_t last_decision_ns = monotonic_ns();
  std::int64_t last_frame_ns = last_decision_ns;
  StallDetector stall(timeout_ns);  // re-qualification after a stall (live sources only)
  FrameResult result;
  const auto push = [&](const FrameResult& r) {
    if (options.replay) {
      while (!results.try_push(r) && state.running.load(std::memory_order_relaxed)) {
        state.processing.beat(monotonic_ns());
        sleep_for_ns(options.idle_poll_ns);
      }
      return;
    }
    if (!results.try_push(r)) state.results_dropped.fetch_add(1, std::memory_order_relaxed);
  };
  // [recording/issue 5] Reasons the daemon adds to every decision of its own.
  const auto daemon_reasons = [&]() -> HoldMask {
    HoldMask m = state.source_fault.load(std::memory_order_relaxed) ? HoldMask{kHoldCameraFault} : HoldMask{0};
    m |= state.external_holds.load(std::memory_order_relaxed);  // watchdog, duplicate_daemon
    if (options.audit_required && !state.recording_healthy.load(std::memory_order_relaxed)) m |= kHoldRecordingFailed;
    return m;
  };

  // [commands/issue 4] Between frames only: every command waiting is applied before the next
  // decision, judged against the newest decision's beam state.
  bool beam_enabled = false;
  const auto apply_commands = [&](std::int64_t now_ns) {
    GateCommand command;
    while (commands.commands.try_pop(command)) {
      const CommandOutcome outcome = apply_gate_command(pipeline, state.armed, beam_enabled, command, now_ns);
      // Cannot fail: the command thread never has more commands outstanding than the ring holds.
      static_cast<void>(commands.outcomes.try_push(outcome));
    }
  };

  while (state.running.load(std::memory_order_relaxed)) {
    const std::int64_t now = monotonic_ns();
    state.processing.beat(now);
    apply_commands(now);  // [commands/issue 4]
    DaemonFramePool::Index slot = 0;
    if (pool.take_filled(slot)) {
      const Frame& frame = pool.frame(slot);
      HoldMask upstream = daemon_reasons();
      if (state.couch_moved.load(std::memory_order_relaxed)) upstream |= kHoldCouchMoved;
      const std::int64_t t0 = monotonic_ns();
      // Processing fell behind: this frame waited longer than a frame period, or frames are
      // queued behind it. A decision on an old frame would gate on where the patient was.
      if (!options.replay && (t0 - frame.capture_ns > options.frame_period_ns || pool.filled_approx() > 0)) {
        upstream |= kHoldOverrun;
        state.overruns.fetch_add(1, std::memory_order_relaxed);
      }
      if (!options.replay && stall.frame(frame.capture_ns)) pipeline.requalify();
      pipeline.process(frame, state.armed.load(std::memory_order_relaxed), upstream, result);
      const std::int64_t t1 = monotonic_ns();
      if (!state.session_couch_ready.load(std::memory_order_relaxed) && pipeline.geometry()) {
        state.session_couch = pipeline.geometry()->couch;
        state.session_couch_ready.store(true, std::memory_order_release);
      }
      // Now and then a copy for the couch re-check (same-sized vectors: no allocation).
      DaemonFramePool::Index snap = 0;
      if (frame.seq % options.snapshot_every_frames == 0 && snapshots.acquire_free(snap)) {
        snapshots.frame(snap) = frame;
        snapshots.publish_filled(snap);
      }
      // [recording/issue 5] A copy for the recorder; none free: the disk is behind, count it.
      if (options.record_frames) {
        RecordFramePool::Index rec = 0;
        if (options.record_frames->acquire_free(rec)) {
          options.record_frames->frame(rec) = frame;
          options.record_frames->publish_filled(rec);
        } else {
          state.frames_not_recorded.fetch_add(1, std::memory_order_relaxed);
        }
      }
      pool.release(slot);  // cannot fail: the free ring holds every slot
      beam_enabled = result.beam_enable;  // [commands/issue 4]
      push(result);
      if (!timings.try_push(static_cast<std::uint32_t>(std::min<std::int64_t>(t1 - t0, UINT32_MAX))))
        state.timings_dropped.fetch_add(1, std::memory_order_relaxed);
      state.frames_processed.fetch_add(1, std::memory_order_relaxed);
      last_frame_ns = last_decision_ns = t1;
      continue;
    }
    // No frame: once the timeout has passed since the last frame, hold every frame period.
    if (!options.replay && now - last_frame_ns > timeout_ns && now - last_decision_ns >= options.frame_period_ns) {
      HoldMask reasons = daemon_reasons();
      pipeline.process_missing_frame(now, state.armed.load(std::memory_order_relaxed), reasons, result);
      beam_enabled = result.beam_enable;  // [commands/issue 4]
      push(result);
      state.missing_frame_decisions.fetch_add(1, std::memory_order_relaxed);
      last_decision_ns = now;
      continue;
    }
    sleep_for_ns(options.idle_poll_ns);
  }
  state.processing_stopped.store(true, std::memory_order_release);
}

}  // namespace respgate
