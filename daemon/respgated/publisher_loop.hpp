#pragma once
// The publisher loop (not real-time): drains the result ring into DDS (a GatingDecision and a
// RespiratorySample per frame) as soon as processing wakes it, publishes DaemonStatus
// periodically (with the capture-to-publish p99 of the last minute), and supervises the other
// threads (supervision.hpp): a late thread holds the beam (watchdog: processing adds the bit to
// its decisions; a late real-time thread makes the publisher publish HOLD on its own as well).
// It also watches for another daemon's decisions for the room (duplicate_daemon.hpp), and
// reports faults once, when they start and end (health_report.hpp). When stop is requested it
// publishes what is left in the result ring (processing has stopped before), an explicit HOLD
// (shutting_down) and a last status.
#include <atomic>
#include <stop_token>
#include <string>
#include <vector>

#include "daemon/respgated/shared_state.hpp"
#include "daemon/respgated/supervision.hpp"
#include "ipc/participant.hpp"

namespace respgate {

struct PublisherOptions {
  std::string room_id;
  std::string source_description;
  std::string gating_region;
  std::string gating_quantity;
  std::vector<std::string> region_names;  // in the pipeline's region order
  std::string version;
  bool secured = false;  // the participant runs with DDS Security (DaemonStatus.secured)
  std::int64_t frame_period_ns = 50'000'000;
  std::int64_t status_period_ns = 1'000'000'000;
  // A decision on a frame captured longer ago than this when it reaches the publisher (the
  // daemon was suspended with decisions in the result ring) is published as a hold
  // (processing_overrun, not qualified). 0: never (replays, whose frames carry recorded times).
  std::int64_t stale_after_ns = 0;
  const ThreadSupervisor* supervisor = nullptr;  // null: nothing supervised (tests)
  // Another participant's decisions for the room hold the beam (duplicate_daemon) until this
  // long after the newest one.
  bool watch_duplicates = true;
  std::int64_t duplicate_release_ns = 2'000'000'000;
  // Every decision published also goes to the recorder (null: none), which it wakes.
  RecordDecisionRing* record = nullptr;
  // A replay waits for room in the recorder's ring (the recorder wakes the publisher as it takes
  // decisions), so that a fast replay's session file holds every decision; live, a full ring
  // loses the decision (counted): the publisher never waits for the disk.
  bool wait_for_recorder = false;
  std::string recording_file;  // for DaemonStatus
};

struct PublisherHealth {
  std::atomic<bool> first_decision{false};  // at least one decision published (READY)
};

void run_publisher(std::stop_token stop, ipc::Participant& participant, ResultRing& results, TimingRing& timings,
                   SharedState& state, PublisherHealth& health, const PublisherOptions& options);

}  // namespace respgate
