#pragma once
// The LINAC side's audit trail: every decision of its room that respgate-linac received, with
// its receive time on this host's CLOCK_MONOTONIC and whether the permit accepted it, one text
// line each. A physicist can tell from it, for every moment the permit was on, which decision
// and which frame it rested on (the permit rests on the newest accepted decision).
//
// The permit loop only copies an entry into a lock-free ring (record(): no allocation, lock or
// I/O); a thread of its own writes the lines and flushes them. If the writer falls behind
// by a whole ring, entries are dropped, counted, and the count is written with the next line.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include "core/rt/spsc_ring.hpp"
#include "drivers/wakeup.hpp"

namespace respgate {

struct DecisionLogEntry {
  std::int64_t received_ns = 0;  // this host's CLOCK_MONOTONIC
  std::uint64_t writer = 0;      // the DDS publication handle
  std::uint64_t decision_seq = 0;
  std::uint64_t frame_seq = 0;
  std::int64_t capture_ns = 0;  // the daemon's clocks, as in the decision
  std::int64_t decision_ns = 0;
  std::uint64_t qualified_since_seq = 0;
  std::uint32_t hold_reasons = 0;
  bool beam_enable = false;
  std::int64_t age_at_receipt_ns = 0;
  bool accepted = false;
};

class DecisionLog {
 public:
  // Opens (appends to) the file and starts the writer thread; throws std::runtime_error naming
  // the file when it cannot be opened.
  explicit DecisionLog(const std::string& path);
  ~DecisionLog();  // writes what is left, joins the writer, closes the file
  DecisionLog(const DecisionLog&) = delete;
  DecisionLog& operator=(const DecisionLog&) = delete;

  // The permit loop's side: never blocks, allocates or touches the file.
  void record(const DecisionLogEntry& entry);
  [[nodiscard]] std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

  static constexpr const char* kColumns =
      "# received_ns writer decision_seq frame_seq capture_ns decision_ns beam_enable hold_reasons "
      "qualified_since_seq age_at_receipt_us accepted";

 private:
  void write_until_stopped(std::stop_token stop);
  void write_pending();

  static constexpr std::size_t kCapacity = 1024;  // 51 s of decisions at 20 Hz
  std::FILE* file_;
  SpscRing<DecisionLogEntry, kCapacity> ring_;
  Wakeup wakeup_;
  std::atomic<std::uint64_t> dropped_{0};
  std::uint64_t dropped_written_ = 0;
  std::jthread writer_;  // last: started once everything above exists, joined first
};

}  // namespace respgate
