#include "daemon/respgated/processing_loop.hpp"

#include <algorithm>
#include <array>

#include "core/gating/stall_detector.hpp"
#include "daemon/respgated/realtime.hpp"
#include "drivers/clock.hpp"

namespace respgate {

namespace {

constexpr std::int64_t kStopDrain_ns = 1'000'000'000;  // far above a publisher's time for a ring of decisions

}  // namespace

void run_processing(std::stop_token stop, Pipeline& pipeline, DaemonFramePool& pool, ResultRing& results,
                    TimingRing& timings, SnapshotPool& snapshots, CommandChannel& commands, SharedState& state,
                    const ProcessingOptions& options) {
  name_this_thread("rg-process");
  if (options.realtime) state.realtime_processing = make_this_thread_realtime(options.rt_priority);

  const auto timeout_ns =
      static_cast<std::int64_t>(options.frame_timeout_periods * static_cast<double>(options.frame_period_ns));
  std::int64_t last_decision_ns = monotonic_ns();
  std::int64_t last_frame_ns = last_decision_ns;
  // Re-qualification after a stall (live sources only); core/gating/stall_detector.hpp says why the
  // decision gap allows at least two frame periods.
  StallDetector stall(timeout_ns, std::max(timeout_ns, 2 * options.frame_period_ns));
  FrameResult result;
  Wakeup& wakeup = state.processing_wakeup;
  std::stop_callback wake_on_stop(stop, [&] { wakeup.notify(); });
  // A replay waits for room even once its stop is requested: the publisher runs until
  // processing has returned (GatingDaemon::stop), so every decision made is published. The
  // wait after the stop is bounded, for a publisher that failed.
  const auto push_waiting = [&](const FrameResult& r) {
    std::int64_t give_up_ns = 0;
    while (true) {
      const std::uint32_t seen = wakeup.epoch();
      if (results.try_push(r)) return;
      const std::int64_t now_ns = monotonic_ns();
      state.processing.beat(now_ns);
      if (stop.stop_requested() && give_up_ns == 0) give_up_ns = now_ns + kStopDrain_ns;
      if (give_up_ns != 0 && now_ns > give_up_ns) break;
      wakeup.wait_for(seen, options.frame_period_ns);
    }
    state.results_dropped.fetch_add(1, std::memory_order_relaxed);
  };
  const auto push = [&](const FrameResult& r) {
    if (options.replay) {
      push_waiting(r);
    } else if (!results.try_push(r)) {
      state.results_dropped.fetch_add(1, std::memory_order_relaxed);
    }
    state.publisher_wakeup.notify();
  };
  // With nothing to do: until the next missing-frame decision is due, a frame period at most
  // (the heartbeat; a replay has no frame timeout).
  const auto idle_wait_ns = [&](std::int64_t now_ns) {
    if (options.replay) return options.frame_period_ns;
    const std::int64_t due_ns = std::max(last_frame_ns + timeout_ns + 1, last_decision_ns + options.frame_period_ns);
    return std::clamp<std::int64_t>(due_ns - now_ns, 0, options.frame_period_ns);
  };
  // Reasons the daemon adds to every decision of its own.
  const auto daemon_reasons = [&]() -> HoldMask {
    HoldMask m = state.source_fault.load(std::memory_order_relaxed) ? HoldMask{kHoldCameraFault} : HoldMask{0};
    m |= state.external_holds.load(std::memory_order_relaxed);  // watchdog, duplicate_daemon
    if (options.audit_required && !state.recording_healthy.load(std::memory_order_relaxed)) m |= kHoldRecordingFailed;
    return m;
  };

  // Operator commands, between frames only: every command waiting is applied before the next
  // decision, disarms first. Their records wait here (fixed array, no allocation) until the
  // next frame is taken, whose seq they carry to the session file.
  std::array<CommandRecord, 64> unstamped;
  std::size_t unstamped_count = 0;
  bool have_frame = false;
  std::uint64_t last_seq = 0;
  const auto hand_over = [&](const CommandRecord& r) {
    if (!options.command_records->try_push(r)) state.command_records_lost.fetch_add(1, std::memory_order_relaxed);
  };
  const auto stamp_records = [&](bool have_seq, std::uint64_t seq) {
    for (std::size_t i = 0; i < unstamped_count; ++i) {
      unstamped[i].has_before_seq = have_seq;
      unstamped[i].before_seq = seq;
      hand_over(unstamped[i]);
    }
    unstamped_count = 0;
  };
  const auto apply_one = [&](const GateCommand& received, std::int64_t now_ns) {
    const GateCommand command = prepare_gate_command(received, pipeline, options.limits);  // as recorded
    const CommandOutcome outcome = apply_gate_command(pipeline, state.armed, command, options.limits, now_ns);
    // Cannot fail: the command thread never has more commands outstanding than the ring holds.
    static_cast<void>(commands.outcomes.try_push(outcome));
    if (!options.command_records) return;
    // Full: before the frame after the last one, which is the next frame unless frames are lost
    // (a replay applies it before the first frame from that seq on: the same moment).
    if (unstamped_count == unstamped.size()) stamp_records(true, have_frame ? last_seq + 1 : 0);
    unstamped[unstamped_count++] = processing_record(command, outcome, now_ns);
  };
  const auto apply_commands = [&](std::int64_t now_ns) {
    GateCommand command;
    while (commands.urgent.try_pop(command)) apply_one(command, now_ns);
    while (commands.commands.try_pop(command)) apply_one(command, now_ns);
  };
  // Replaying a recorded session: its commands, before the frames they preceded.
  std::size_t next_recorded = 0;
  const auto apply_recorded = [&](std::uint64_t seq, std::int64_t now_ns) {
    const auto* recorded = options.recorded_commands;
    for (; recorded && next_recorded < recorded->size() && (*recorded)[next_recorded].before_seq <= seq;
         ++next_recorded) {
      const GateCommand& command = (*recorded)[next_recorded].command;
      CommandOutcome outcome;
      if (!change_gate(pipeline, state.armed, command)) outcome.refusal = ApplyRefusal::kInvalidForSession;
      outcome.state = snapshot_gate_state(pipeline, state.armed.load(std::memory_order_relaxed));
      if (!options.command_records) continue;
      CommandRecord r = processing_record(command, outcome, now_ns);
      r.replayed = true;
      r.has_before_seq = true;
      r.before_seq = seq;
      hand_over(r);
    }
  };

  while (!stop.stop_requested()) {
    const std::uint32_t epoch = wakeup.epoch();  // before the rings are looked at: no wake-up is lost
    const std::int64_t now = monotonic_ns();
    state.processing.beat(now);
    apply_commands(now);
    DaemonFramePool::Index slot = 0;
    if (pool.take_filled(slot)) {
      const Frame& frame = pool.frame(slot);
      if (options.command_records) stamp_records(true, frame.seq);
      apply_recorded(frame.seq, now);
      have_frame = true;
      last_seq = frame.seq;
      HoldMask upstream = daemon_reasons();
      if (state.couch_moved.load(std::memory_order_relaxed)) upstream |= kHoldCouchMoved;
      const std::int64_t t0 = monotonic_ns();
      // Processing fell behind: this frame waited longer than a frame period, or frames are
      // queued behind it. A decision on an old frame would gate on where the patient was.
      if (!options.replay && (t0 - frame.capture_ns > options.frame_period_ns || pool.filled_approx() > 0)) {
        upstream |= kHoldOverrun;
        state.overruns.fetch_add(1, std::memory_order_relaxed);
      }
      if (!options.replay && stall.frame(frame.capture_ns, t0)) pipeline.requalify();
      pipeline.process(frame, state.armed.load(std::memory_order_relaxed), upstream, result);
      const std::int64_t t1 = monotonic_ns();
      if (!state.session_couch_ready.load(std::memory_order_relaxed) && pipeline.geometry()) {
        state.session_couch = pipeline.geometry()->couch;
        state.session_couch_ready.store(true, std::memory_order_release);
      }
      // Now and then a copy for the couch re-check (same-sized vectors: no allocation): the
      // frame this decision's points were built from (calibrated, filtered), as the session's
      // couch was detected on; not the raw frame, whose noise and missing calibration the
      // re-check would read as a vanished or shifted couch.
      DaemonFramePool::Index snap = 0;
      const Frame& seen = pipeline.filtered_frame();
      if (frame.seq % options.snapshot_every_frames == 0 && seen.seq == frame.seq && snapshots.acquire_free(snap)) {
        snapshots.frame(snap) = seen;
        snapshots.publish_filled(snap);
        state.couch_check_wakeup.notify();
      }
      // A copy for the recorder; none free: the disk is behind, count it.
      if (options.record_frames) {
        RecordFramePool::Index rec = 0;
        if (options.record_frames->acquire_free(rec)) {
          options.record_frames->frame(rec) = frame;
          options.record_frames->publish_filled(rec);
          state.recorder_wakeup.notify();
        } else {
          state.frames_not_recorded.fetch_add(1, std::memory_order_relaxed);
        }
      }
      pool.release(slot);  // cannot fail: the free ring holds every slot
      state.acquisition_wakeup.notify();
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
      push(result);
      state.missing_frame_decisions.fetch_add(1, std::memory_order_relaxed);
      last_decision_ns = now;
      stall.decided(now);
      continue;
    }
    wakeup.wait_for(epoch, idle_wait_ns(now));
  }
  if (options.command_records) stamp_records(false, 0);  // applied after the last frame
}

}  // namespace respgate
