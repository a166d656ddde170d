#pragma once
// The publisher thread (not real-time): drains the result ring into DDS (a GatingDecision
// and a RespiratorySample per frame), publishes DaemonStatus periodically, and supervises the
// real-time threads: a missed heartbeat publishes HOLD (watchdog) on its own and marks the
// pipeline unhealthy, which stops the systemd watchdog pings.
#include <atomic>
#include <string>
#include <vector>

#include "daemon/respgated/shared_state.hpp"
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
  std::int64_t heartbeat_timeout_ns = 500'000'000;
  // [recording/issue 5] Every decision published also goes to the recorder (null: none).
  RecordDecisionRing* record = nullptr;
  std::string recording_file;  // for DaemonStatus
};

struct PublisherHealth {
  std::atomic<bool> healthy{false};        // fresh decisions are flowing and heartbeats are on time
  std::atomic<bool> first_decision{false}; // at least one decision published (READY)
};

void run_publisher(ipc::Participant& participant, ResultRing& results, TimingRing& timings,
                   SharedState& state, PublisherHealth& health, const PublisherOptions& options);

}  // namespace respgate
