#include "core/gating/beam_permit.hpp"

#include <algorithm>

namespace respgate {

const char* describe(PermitOffReason r) {
  switch (r) {
    case PermitOffReason::kNone: return "permit";
    case PermitOffReason::kNoDecision: return "no decision yet";
    case PermitOffReason::kHeld: return "decision holds the beam";
    case PermitOffReason::kStale: return "newest decision older than the deadline (none came since)";
    case PermitOffReason::kWriterLost: return "respgated lost (liveliness)";
    case PermitOffReason::kConflict: return "two respgated writers for one room";
    case PermitOffReason::kRequalifying: return "waiting for the gate to re-qualify after a silence or a new writer";
    case PermitOffReason::kDelayed:
      return "decisions arrive made longer ago than the deadline (network delay, or the clocks are not synchronised)";
    case PermitOffReason::kClockAhead:
      return "decisions arrive from this host's future (the daemon's clock runs ahead: synchronise the clocks)";
  }
  return "unknown";
}

const BeamPermit::Writer* BeamPermit::find(std::uint64_t handle) const {
  for (std::size_t i = 0; i < writer_count_; ++i)
    if (writers_[i].handle == handle) return &writers_[i];
  return nullptr;
}

BeamPermit::Writer& BeamPermit::track(std::uint64_t handle) {
  if (const Writer* w = find(handle)) return writers_[static_cast<std::size_t>(w - writers_.data())];
  if (writer_count_ < kMaxWriters) {
    writers_[writer_count_] = Writer{handle, false, false, 0, false, 0};
    return writers_[writer_count_++];
  }
  // Full: forget the writer heard of longest ago, never the adopted one.
  std::size_t oldest = kMaxWriters;
  for (std::size_t i = 0; i < kMaxWriters; ++i) {
    if (have_current_ && writers_[i].handle == newest_.writer) continue;
    if (oldest == kMaxWriters || writers_[i].last_received_ns < writers_[oldest].last_received_ns) oldest = i;
  }
  writers_[oldest] = Writer{handle, false, false, 0, false, 0};
  return writers_[oldest];
}

std::int64_t BeamPermit::age_at(std::int64_t now_ns) const {
  // Within the tolerance a decision from the future counts as made at its receipt.
  return std::max<std::int64_t>(newest_.age_at_receipt_ns, 0) + (now_ns - newest_.received_ns);
}

bool BeamPermit::current_gone(std::int64_t now_ns) const {
  const Writer* w = find(newest_.writer);
  return w == nullptr || !w->alive || age_at(now_ns) >= config_.deadline_ns;
}

PermitOffReason BeamPermit::timeliness(const DecisionEvent& d) const {
  if (d.age_at_receipt_ns < -config_.clock_tolerance_ns) return PermitOffReason::kClockAhead;
  if (d.age_at_receipt_ns >= config_.deadline_ns) return PermitOffReason::kDelayed;
  return PermitOffReason::kNone;
}

void BeamPermit::adopt(const DecisionEvent& d) {
  ++accepted_;
  have_current_ = true;
  newest_ = d;
  barrier_seq_ = d.decision_seq;  // its sequence starts afresh: qualification must come after
}

bool BeamPermit::on_decision(const DecisionEvent& d) {
  const bool was_gone = have_current_ && current_gone(d.received_ns);
  Writer& w = track(d.writer);
  w.last_received_ns = d.received_ns;
  if (have_current_ && d.writer != newest_.writer && !was_gone) {
    ++rejected_;  // a second writer for the room: refused, and a conflict, however old its decision
    w.alive = true;
    w.lost = false;
    w.refused = true;
    w.last_refused_ns = d.received_ns;
    return false;
  }
  if (const PermitOffReason untimely = timeliness(d); untimely != PermitOffReason::kNone) {
    // Not accepted: for the permit the writer stayed silent, so that the decisions after the
    // delay find the newest accepted one past the deadline and wait for re-qualification.
    ++rejected_;
    ++untimely_;
    last_untimely_reason_ = untimely;
    last_untimely_ns_ = d.received_ns;
    return false;
  }
  const bool was_lost = !w.alive || w.lost;
  w.alive = true;  // it just wrote
  w.lost = false;
  if (!have_current_ || d.writer != newest_.writer) {
    adopt(d);
    return true;
  }
  if (d.decision_seq <= newest_.decision_seq) {
    ++rejected_;  // duplicate or out of order
    return false;
  }
  // Back after a silence: the gate must re-qualify after the last decision before it.
  if (was_lost || age_at(d.received_ns) >= config_.deadline_ns)
    barrier_seq_ = std::max(barrier_seq_, newest_.decision_seq);
  newest_ = d;
  ++accepted_;
  return true;
}

void BeamPermit::on_writer_alive(std::uint64_t writer, bool alive) {
  for (std::size_t i = 0; i < writer_count_; ++i)
    if (writers_[i].handle == writer) {
      writers_[i].alive = alive;
      if (!alive) writers_[i].lost = true;
    }
}

void BeamPermit::on_liveliness_unknown() {
  for (std::size_t i = 0; i < writer_count_; ++i) {
    writers_[i].alive = false;
    writers_[i].lost = true;
  }
}

PermitOffReason BeamPermit::off_reason(std::int64_t now_ns) const {
  if (!have_current_)
    return last_untimely_ns_ != 0 && now_ns - last_untimely_ns_ < config_.deadline_ns ? last_untimely_reason_
                                                                                      : PermitOffReason::kNoDecision;
  for (std::size_t i = 0; i < writer_count_; ++i) {
    const Writer& w = writers_[i];
    // A decision of another writer was refused lately, whether that writer is alive or not.
    if (w.handle != newest_.writer && w.refused &&
        now_ns - w.last_refused_ns < kConflictQuietDeadlines * config_.deadline_ns)
      return PermitOffReason::kConflict;
  }
  const Writer* current = find(newest_.writer);
  if (current == nullptr || !current->alive) return PermitOffReason::kWriterLost;
  if (age_at(now_ns) >= config_.deadline_ns) return why_too_old(now_ns);
  if (!newest_.beam_enable || newest_.hold_reasons != 0) return PermitOffReason::kHeld;
  if (newest_.qualified_since_seq <= barrier_seq_) return PermitOffReason::kRequalifying;
  return PermitOffReason::kNone;
}

// The newest accepted decision is as old as the deadline: say whether decisions stopped coming
// (a silence) or keep coming too old (delay, clocks).
PermitOffReason BeamPermit::why_too_old(std::int64_t now_ns) const {
  if (last_untimely_ns_ > newest_.received_ns && now_ns - last_untimely_ns_ < config_.deadline_ns)
    return last_untimely_reason_;
  const std::int64_t since_receipt_ns = now_ns - newest_.received_ns;
  return newest_.age_at_receipt_ns > since_receipt_ns ? PermitOffReason::kDelayed : PermitOffReason::kStale;
}

}  // namespace respgate
