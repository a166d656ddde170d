#include "core/beam_permit.hpp"

#include <algorithm>

namespace respgate {

const char* describe(PermitOffReason r) {
  switch (r) {
    case PermitOffReason::kNone: return "permit";
    case PermitOffReason::kNoDecision: return "no decision yet";
    case PermitOffReason::kHeld: return "decision holds the beam";
    case PermitOffReason::kStale: return "newest decision older than the deadline";
    case PermitOffReason::kWriterLost: return "respgated lost (liveliness)";
    case PermitOffReason::kConflict: return "two respgated writers for one room";
    case PermitOffReason::kRequalifying: return "waiting for the gate to re-qualify after a silence or a new writer";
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
    writers_[writer_count_] = Writer{handle, false, false, 0};
    return writers_[writer_count_++];
  }
  // Full: forget the writer heard of longest ago, never the adopted one.
  std::size_t oldest = kMaxWriters;
  for (std::size_t i = 0; i < kMaxWriters; ++i) {
    if (have_current_ && writers_[i].handle == newest_.writer) continue;
    if (oldest == kMaxWriters || writers_[i].last_received_ns < writers_[oldest].last_received_ns) oldest = i;
  }
  writers_[oldest] = Writer{handle, false, false, 0};
  return writers_[oldest];
}

bool BeamPermit::current_gone(std::int64_t now_ns) const {
  const Writer* w = find(newest_.writer);
  return w == nullptr || !w->alive || now_ns - newest_.received_ns >= config_.deadline_ns;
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
  const bool was_lost = !w.alive || w.lost;
  w.alive = true;  // it just wrote
  w.lost = false;
  w.last_received_ns = d.received_ns;
  if (!have_current_) {
    adopt(d);
    return true;
  }
  if (d.writer != newest_.writer) {
    if (!was_gone) {
      ++rejected_;  // a second writer for the room: refused, and a conflict while it writes
      return false;
    }
    adopt(d);
    return true;
  }
  if (d.decision_seq <= newest_.decision_seq) {
    ++rejected_;  // duplicate or out of order
    return false;
  }
  // Back after a silence: the gate must re-qualify after the last decision before it.
  if (was_lost || d.received_ns - newest_.received_ns >= config_.deadline_ns)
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
  if (!have_current_) return PermitOffReason::kNoDecision;
  for (std::size_t i = 0; i < writer_count_; ++i) {
    const Writer& w = writers_[i];
    // Another writer of the room that is alive and wrote within the deadline (a writer known
    // to be gone, e.g. a daemon that shut down cleanly, conflicts with nobody).
    if (w.handle != newest_.writer && w.alive && now_ns - w.last_received_ns < config_.deadline_ns)
      return PermitOffReason::kConflict;
  }
  const Writer* current = find(newest_.writer);
  if (current == nullptr || !current->alive) return PermitOffReason::kWriterLost;
  if (now_ns - newest_.received_ns >= config_.deadline_ns) return PermitOffReason::kStale;
  if (!newest_.beam_enable || newest_.hold_reasons != 0) return PermitOffReason::kHeld;
  if (newest_.qualified_since_seq <= barrier_seq_) return PermitOffReason::kRequalifying;
  return PermitOffReason::kNone;
}

}  // namespace respgate
