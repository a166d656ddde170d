#pragma once
// The LINAC side's beam permit, a state machine of its own (respgate-linac uses it).
//
// The permit is on only while all of these hold:
//   - the newest accepted decision enables the beam (beam_enable and an empty hold mask);
//   - it was received less than deadline_ns ago (receive time: the daemon's clock may be on
//     another host);
//   - its writer is alive (DDS liveliness) and is the only writer of the room.
// A decision is accepted only if its decision_seq is greater than the last accepted one of the
// same writer: duplicates and out-of-order samples never turn the permit on. A new writer (a
// restarted daemon) is adopted once the old one is gone (not alive, or silent past the
// deadline); while two writers speak at once the permit is off (conflict).
#include <cstdint>

#include "core/hold_reasons.hpp"

namespace respgate {

struct PermitConfig {
  std::int64_t deadline_ns = 150'000'000;  // three frame periods at 20 Hz
};

struct DecisionEvent {
  std::uint64_t writer = 0;  // identifies the writer (the DDS publication handle)
  std::uint64_t decision_seq = 0;
  bool beam_enable = false;
  HoldMask hold_reasons = 0;
  std::int64_t received_ns = 0;  // local monotonic receive time
};

enum class PermitOffReason {
  kNone = 0,
  kNoDecision,    // nothing accepted yet
  kHeld,          // the newest decision holds the beam
  kStale,         // the newest decision is older than the deadline
  kWriterLost,    // liveliness lost
  kConflict,      // two writers for one room
};

const char* describe(PermitOffReason r);

class BeamPermit {
 public:
  explicit BeamPermit(PermitConfig config = {}) : config_(config) {}

  // Returns false when the decision was not accepted (duplicate, out of order, conflict).
  bool on_decision(const DecisionEvent& d);
  void on_writer_alive(std::uint64_t writer, bool alive);
  // The permit now, and why not.
  [[nodiscard]] bool permit(std::int64_t now_ns) const { return off_reason(now_ns) == PermitOffReason::kNone; }
  [[nodiscard]] PermitOffReason off_reason(std::int64_t now_ns) const;

  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }
  [[nodiscard]] std::int64_t newest_received_ns() const { return newest_.received_ns; }
  [[nodiscard]] std::uint64_t newest_seq() const { return newest_.decision_seq; }

 private:
  PermitConfig config_;
  bool have_writer_ = false;
  bool writer_alive_ = false;
  bool conflict_ = false;
  std::int64_t conflict_seen_ns_ = 0;
  DecisionEvent newest_{};
  std::uint64_t rejected_ = 0;
};

}  // namespace respgate
