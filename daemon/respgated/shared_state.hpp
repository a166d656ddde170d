#pragma once
// What the daemon's threads share: flags, counters, heartbeats and wake-ups, all lock-free.
// Frames and results themselves travel through SPSC rings (core/rt/spsc_ring.hpp); the thread
// that fills a ring wakes the one that empties it (wakeup.hpp). Stopping is not in here:
// every loop stops by its thread's stop token (loop_thread.hpp).
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "core/gating/hold_reasons.hpp"
#include "core/geometry/plane_fit.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/rt/frame_pool.hpp"
#include "core/rt/spsc_ring.hpp"
#include "drivers/wakeup.hpp"

namespace respgate {

inline constexpr std::size_t kFrameSlots = 8;
using DaemonFramePool = FramePool<kFrameSlots>;
using ResultRing = SpscRing<FrameResult, 64>;
using TimingRing = SpscRing<std::uint32_t, 1024>;  // processing time per frame, ns
using SnapshotPool = FramePool<2>;                 // frames for the couch re-check thread
// To the recorder thread: every published decision (from the publisher), and frame copies
// (from processing, when frames are recorded). The recorder drains the
// decision ring into memory of its own at once, so a slow disk never fills it.
using RecordDecisionRing = SpscRing<FrameResult, 1024>;
using RecordFramePool = FramePool<16>;

struct Heartbeat {
  std::atomic<std::int64_t> last_ns{0};
  void beat(std::int64_t now_ns) { last_ns.store(now_ns, std::memory_order_relaxed); }
};

struct SharedState {
  std::atomic<bool> armed{false};
  std::atomic<bool> source_fault{false};  // the source reported a fault on its newest read
  std::atomic<bool> source_ended{false};
  std::atomic<bool> loop_failed{false};  // a loop ended on an exception (loop_thread.hpp): the daemon stops
  std::atomic<bool> realtime_acquisition{false};
  std::atomic<bool> realtime_processing{false};

  // Every long-running thread beats at the top of its loop; supervision.hpp says how late
  // each may be. recorder and couch_check beat only when those threads run.
  Heartbeat acquisition, processing, publisher, commands, recorder, couch_check;
  // Each loop sleeps on its own wake-up, bounded, when there is nothing to do; whoever hands
  // it work notifies it. processing: a frame, a command, room in the result ring (replay);
  // acquisition: a free frame slot (replay); publisher: a result; recorder: a decision or a
  // frame copy; couch_check: a snapshot.
  Wakeup processing_wakeup, acquisition_wakeup, publisher_wakeup, recorder_wakeup, couch_check_wakeup;
  // Reasons the non-real-time threads add to every decision processing makes: watchdog (a
  // thread missed its beat, set by the publisher's supervision) and duplicate_daemon (another
  // respgated decides for this room). Set and cleared with fetch_or / fetch_and.
  std::atomic<HoldMask> external_holds{0};

  // The source is lost: no frame for the lost timeout, reads failing or timing out. The
  // acquisition thread reopens it with a backoff; source_fault stays set until a frame comes.
  std::atomic<bool> source_lost{false};
  std::atomic<bool> source_lost_by_fault{false};  // lost with failing reads (else: silent)
  std::atomic<std::int64_t> last_frame_ns{0};     // monotonic, when the newest frame was read
  std::atomic<std::uint64_t> source_reopens{0};   // reopen attempts, successful or not
  std::atomic<std::uint64_t> source_reopen_failures{0};

  std::atomic<std::uint64_t> frames_received{0};
  std::atomic<std::uint64_t> frames_dropped{0};  // no free slot: processing fell behind
  std::atomic<std::uint64_t> source_timeouts{0};
  std::atomic<std::uint64_t> source_faults{0};
  std::atomic<std::uint64_t> frames_processed{0};
  std::atomic<std::uint64_t> overruns{0};  // frames decided late (processing_overrun)
  std::atomic<std::uint64_t> missing_frame_decisions{0};
  std::atomic<std::uint64_t> results_dropped{0};  // result ring full: publisher fell behind
  std::atomic<std::uint64_t> timings_dropped{0};
  std::atomic<std::uint64_t> decisions_published{0};
  std::atomic<std::uint64_t> publish_errors{0};
  std::atomic<std::int64_t> last_decision_published_ns{0};
  std::atomic<std::uint32_t> last_hold_reasons{0};

  // Operator commands (command thread). armed above is written by the processing thread (an
  // arm/disarm command, between frames) once the threads run.
  std::atomic<std::uint64_t> commands_received{0};  // of this room
  std::atomic<std::uint64_t> commands_accepted{0};
  std::atomic<std::uint64_t> commands_refused{0};
  std::atomic<std::uint64_t> commands_other_room{0};    // ignored silently
  std::atomic<std::uint64_t> commands_rate_limited{0};  // dropped: beyond the issuer's rate limit
  // Commands not in the session file: the recorder's ring had no room, or the writer refused the record.
  std::atomic<std::uint64_t> command_records_lost{0};

  // The couch plane the session's regions were frozen on: written once by processing, before
  // session_couch_ready is set (release); read by the couch re-check after it (acquire).
  Plane session_couch;
  std::atomic<bool> session_couch_ready{false};
  std::atomic<bool> couch_moved{false};  // set by the re-check, read by processing
  std::atomic<std::uint64_t> couch_checks{0};

  // Written by the recorder thread (recorder_loop.hpp), except
  // frames_not_recorded (processing: no free frame slot) and decisions_not_recorded (also the
  // publisher: the ring was full).
  enum class Recording : int { kOff = 0, kOk = 1, kFailed = 2 };
  std::atomic<int> recording{0};
  std::atomic<bool> recording_healthy{true};  // false: decisions are not being recorded (audit holds)
  std::atomic<std::uint64_t> frames_recorded{0};
  std::atomic<std::uint64_t> frames_not_recorded{0};
  std::atomic<std::uint64_t> decisions_recorded{0};
  std::atomic<std::uint64_t> decisions_not_recorded{0};
  std::atomic<std::uint64_t> recording_bytes{0};
  std::atomic<std::uint64_t> recorder_faults{0};  // exceptions caught in the recorder's loop (recorder_loop.hpp)
  // The session file being written, once the recorder has started another (null: the first):
  // set by the recorder, read by the publisher for DaemonStatus. Neither is a real-time thread,
  // so the short internal lock of an atomic shared_ptr is fine here.
  std::atomic<std::shared_ptr<const std::string>> recording_file;
};

}  // namespace respgate
