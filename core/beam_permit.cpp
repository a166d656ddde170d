#include "core/beam_permit.hpp"

namespace respgate {

const char* describe(PermitOffReason r) {
  switch (r) {
    case PermitOffReason::kNone: return "permit";
    case PermitOffReason::kNoDecision: return "no decision yet";
    case PermitOffReason::kHeld: return "decision holds the beam";
    case PermitOffReason::kStale: return "newest decision older than the deadline";
    case PermitOffReason::kWriterLost: return "respgated lost (liveliness)";
    case PermitOffReason::kConflict: return "two respgated writers for one room";
  }
  return "unknown";
}

bool BeamPermit::on_decision(const DecisionEvent& d) {
  if (have_writer_ && d.writer != newest_.writer) {
    const bool old_gone = !writer_alive_ || d.received_ns - newest_.received_ns >= config_.deadline_ns;
    if (!old_gone) {
      conflict_ = true;
      conflict_seen_ns_ = d.received_ns;
      ++rejected_;
      return false;
    }
    have_writer_ = false;  // adopt the new writer: its sequence starts afresh
  }
  if (have_writer_ && d.decision_seq <= newest_.decision_seq) {
    ++rejected_;  // duplicate or out of order
    return false;
  }
  if (conflict_ && d.received_ns - conflict_seen_ns_ >= config_.deadline_ns) conflict_ = false;
  have_writer_ = true;
  writer_alive_ = true;  // it just wrote
  newest_ = d;
  return true;
}

void BeamPermit::on_writer_alive(std::uint64_t writer, bool alive) {
  if (have_writer_ && writer == newest_.writer) writer_alive_ = alive;
}

PermitOffReason BeamPermit::off_reason(std::int64_t now_ns) const {
  if (!have_writer_) return PermitOffReason::kNoDecision;
  if (conflict_ && now_ns - conflict_seen_ns_ < config_.deadline_ns) return PermitOffReason::kConflict;
  if (!writer_alive_) return PermitOffReason::kWriterLost;
  if (now_ns - newest_.received_ns >= config_.deadline_ns) return PermitOffReason::kStale;
  if (!newest_.beam_enable || newest_.hold_reasons != 0) return PermitOffReason::kHeld;
  return PermitOffReason::kNone;
}

}  // namespace respgate
