#pragma once
// The LINAC side's beam permit, a state machine of its own (respgate-linac uses it).
//
// Writers. Every DDS writer that delivered a decision for this room is tracked on its own
// (its publication handle): its liveliness (on_writer_alive, from per-writer liveliness
// events) and the receive time of its newest decision (its own deadline). Writers that never
// wrote for this room (other rooms' daemons) are not tracked at all, so they can neither mask
// nor disturb anything. One writer is adopted as the room's daemon: the first one, and later a
// new one (a restarted daemon) only once the adopted one is gone (not alive, or silent for the
// deadline). A decision from any other writer of the room is refused, and the permit stays off
// until kConflictQuietDeadlines deadlines after the last refused one (conflict): a second writer
// for the room holds, never keeps the permit on, and one that writes in bursts opens no windows.
//
// The permit is on only while all of these hold:
//   - no decision of another writer of the room was refused in the last
//     kConflictQuietDeadlines deadlines (no conflict);
//   - the adopted writer is alive and the picture of the patient its newest accepted
//     decision rests on is younger than deadline_ns: its age when it arrived
//     (age_at_receipt_ns, below) plus the time since. A constant network delay therefore counts: a
//     decision that arrives already as old as the deadline is refused (delayed), and one that
//     arrives from more than clock_tolerance_ns in this host's future is refused too (the
//     daemon's clock runs ahead, and its ages cannot be trusted). Both clocks must be
//     synchronised (NTP or PTP); a clock that runs behind makes decisions look older and holds,
//     one that runs ahead by less than the tolerance shortens the real bound by that much;
//   - that decision enables the beam (beam_enable and an empty hold mask);
//   - it reports the gate qualified after the requalification barrier
//     (qualified_since_seq > barrier, see core/gating/qualification.hpp). The barrier is the
//     decision_seq of the last decision accepted before a silence: when a decision of the
//     adopted writer arrives once the previous one is deadline_ns old or more (a silence, or
//     a delay during which decisions were refused), or after its liveliness was lost, the barrier becomes that previous
//     decision's seq S, so the beam comes back only once the daemon's gate has seen a complete regular cycle after S.
//     For a newly adopted writer the barrier is its first accepted decision_seq.
// Decisions of the adopted writer are accepted only with a decision_seq greater than the last
// accepted one: duplicates and out-of-order samples never turn the permit on.
// Pure computation, fixed-size (at most kMaxWriters writers are tracked; the one heard of
// longest ago is forgotten first, never the adopted one).
#include <array>
#include <cstddef>
#include <cstdint>

#include "core/gating/hold_reasons.hpp"

namespace respgate {

struct PermitConfig {
  std::int64_t deadline_ns = 150'000'000;  // three frame periods at 20 Hz
  // How far a decision may come from this host's future before it is refused: the daemon's
  // clock runs ahead. NTP keeps hosts on one LAN within a millisecond or two.
  std::int64_t clock_tolerance_ns = 20'000'000;
};

struct DecisionEvent {
  std::uint64_t writer = 0;  // identifies the writer (the DDS publication handle)
  std::uint64_t decision_seq = 0;
  std::uint64_t qualified_since_seq = 0;
  bool beam_enable = false;
  HoldMask hold_reasons = 0;
  std::int64_t received_ns = 0;  // local monotonic receive time
  // How old the decision's picture of the patient was at receipt: this host's wall clock
  // minus the decision's decision_utc_ns, plus its frame's age when it was made (negative:
  // the daemon's clock runs ahead of this host's).
  std::int64_t age_at_receipt_ns = 0;
};

enum class PermitOffReason {
  kNone = 0,
  kNoDecision,    // nothing accepted yet
  kHeld,          // the newest decision holds the beam
  kStale,         // the newest decision is older than the deadline
  kWriterLost,    // liveliness lost
  kConflict,      // two writers for one room
  kRequalifying,  // after a silence or a new writer: the gate has not re-qualified since
  kDelayed,       // decisions arrive made longer ago than the deadline (network delay, or clocks)
  kClockAhead,    // decisions arrive from this host's future (the daemon's clock runs ahead)
};

const char* describe(PermitOffReason r);

class BeamPermit {
 public:
  static constexpr std::size_t kMaxWriters = 8;
  static constexpr std::int64_t kConflictQuietDeadlines = 10;

  explicit BeamPermit(PermitConfig config = {}) : config_(config) {}

  // Returns false when the decision was not accepted (duplicate, out of order, conflict,
  // delayed, from the future).
  bool on_decision(const DecisionEvent& d);
  // A liveliness change of one writer (ignored for writers that never wrote for this room).
  void on_writer_alive(std::uint64_t writer, bool alive);
  // Liveliness events were lost: every writer counts as lost until it writes again.
  void on_liveliness_unknown();
  // The permit now, and why not.
  [[nodiscard]] bool permit(std::int64_t now_ns) const { return off_reason(now_ns) == PermitOffReason::kNone; }
  [[nodiscard]] PermitOffReason off_reason(std::int64_t now_ns) const;

  [[nodiscard]] std::uint64_t accepted() const { return accepted_; }
  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }
  [[nodiscard]] std::int64_t newest_received_ns() const { return newest_.received_ns; }
  [[nodiscard]] std::uint64_t newest_seq() const { return newest_.decision_seq; }
  [[nodiscard]] std::uint64_t barrier_seq() const { return barrier_seq_; }
  [[nodiscard]] std::uint64_t adopted_writer() const { return have_current_ ? newest_.writer : 0; }
  // How long ago the newest accepted decision was made, by this host's clock (-1: none yet).
  [[nodiscard]] std::int64_t newest_age_ns(std::int64_t now_ns) const { return have_current_ ? age_at(now_ns) : -1; }
  [[nodiscard]] std::uint64_t untimely() const { return untimely_; }

 private:
  struct Writer {
    std::uint64_t handle = 0;
    bool alive = false;
    bool lost = false;  // liveliness was lost since its last decision (whatever came after)
    std::int64_t last_received_ns = 0;
    bool refused = false;  // it spoke while another writer was adopted
    std::int64_t last_refused_ns = 0;
  };
  Writer& track(std::uint64_t handle);
  [[nodiscard]] const Writer* find(std::uint64_t handle) const;
  [[nodiscard]] bool current_gone(std::int64_t now_ns) const;
  void adopt(const DecisionEvent& d);
  [[nodiscard]] PermitOffReason timeliness(const DecisionEvent& d) const;
  [[nodiscard]] std::int64_t age_at(std::int64_t now_ns) const;
  [[nodiscard]] PermitOffReason why_too_old(std::int64_t now_ns) const;

  PermitConfig config_;
  std::array<Writer, kMaxWriters> writers_{};
  std::size_t writer_count_ = 0;
  bool have_current_ = false;
  DecisionEvent newest_{};  // of the adopted writer
  std::uint64_t barrier_seq_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t untimely_ = 0;  // refused as delayed or from the future
  PermitOffReason last_untimely_reason_ = PermitOffReason::kNone;
  std::int64_t last_untimely_ns_ = 0;
};

}  // namespace respgate
