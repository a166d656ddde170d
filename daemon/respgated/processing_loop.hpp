#pragma once
// The processing loop: takes frames from the pool, runs the pipeline and the gate, and
// pushes one FrameResult per frame to the publisher (and wakes it). When no frame arrives
// within the frame timeout it decides HOLD (no_fresh_frame) once per frame period, so the
// gate never goes silent. Never allocates, locks, logs or sleep-polls in steady state: with
// nothing to do it waits on SharedState::processing_wakeup (a new frame or command wakes it)
// until the next missing-frame decision is due, a frame period at most.
// Operator commands from commands.commands are applied between frames (before the next frame
// or missing-frame decision) and answered on commands.outcomes. Returns when stop is requested.
#include <stop_token>

#include "core/pipeline/pipeline.hpp"
#include "daemon/respgated/command_record.hpp"
#include "daemon/respgated/commands.hpp"
#include "daemon/respgated/recorded_commands.hpp"
#include "daemon/respgated/shared_state.hpp"

namespace respgate {

struct ProcessingOptions {
  bool realtime = false;
  int rt_priority = 70;
  std::int64_t frame_period_ns = 50'000'000;
  double frame_timeout_periods = 1.5;
  std::uint64_t snapshot_every_frames = 100;  // a frame copy for the couch re-check this often
  // A recorded session instead of a camera: its frames carry their recorded times, so there
  // is no lateness to judge (no processing_overrun) and no frame timeout (a gap in the file is
  // the file's); a full result ring is waited for (the publisher wakes the wait), never
  // dropped, so the replay publishes every decision. Not for a live camera.
  bool replay = false;
  // Frame copies for the recorder (null: frames are not recorded), and whether decisions that cannot be recorded hold
  // the beam (recording_failed).
  RecordFramePool* record_frames = nullptr;
  bool audit_required = false;
  // Operator commands: the clinical window limits; where the record of every command applied
  // or refused goes (null: not recorded), stamped with the frame before which it was applied;
  // and, replaying a session, the commands it recorded (null: none), re-applied before the
  // same frames.
  WindowLimits limits;
  CommandRecordRing* command_records = nullptr;
  const std::vector<ScheduledCommand>* recorded_commands = nullptr;
};

void run_processing(std::stop_token stop, Pipeline& pipeline, DaemonFramePool& pool, ResultRing& results,
                    TimingRing& timings, SnapshotPool& snapshots, CommandChannel& commands, SharedState& state,
                    const ProcessingOptions& options);

}  // namespace respgate
