#include <catch2/catch.hpp>

#include "core/gating/beam_permit.hpp"

using namespace respgate;

namespace {
constexpr std::int64_t kMs = 1'000'000;
// An enabling decision whose gate has been qualified since decision `since` (0: not qualified).
DecisionEvent enable(std::uint64_t seq, std::int64_t at_ms, std::uint64_t writer = 1, std::uint64_t since = 0) {
  return {writer, seq, since, true, 0, at_ms * kMs};
}
// The same, arriving `age_ms` after it was made by the daemon's clock.
DecisionEvent enable_aged(std::uint64_t seq, std::int64_t at_ms, std::int64_t age_ms, std::uint64_t since) {
  DecisionEvent d = enable(seq, at_ms, 1, since);
  d.age_at_receipt_ns = age_ms * kMs;
  return d;
}
// A writer adopted with decision 1 and qualified since decision 2: the permit is on from 2.
BeamPermit qualified_permit(std::uint64_t writer = 1) {
  BeamPermit p;
  p.on_decision(enable(1, 0, writer));
  p.on_decision(enable(2, 10, writer, 2));
  return p;
}
}  // namespace

TEST_CASE("permit: on only for a fresh enabling decision, off at the deadline") {
  BeamPermit p;  // deadline 150 ms
  CHECK(p.off_reason(0) == PermitOffReason::kNoDecision);
  REQUIRE(p.on_decision(enable(1, 0)));
  // A new writer: its gate must report qualification after its first decision.
  CHECK(p.off_reason(1 * kMs) == PermitOffReason::kRequalifying);
  REQUIRE(p.on_decision(enable(2, 10, 1, 1)));
  CHECK(p.off_reason(11 * kMs) == PermitOffReason::kRequalifying);  // qualified since 1: not after it
  REQUIRE(p.on_decision(enable(3, 20, 1, 3)));
  CHECK(p.permit(20 * kMs));
  CHECK(p.permit(169 * kMs));
  CHECK(p.off_reason(170 * kMs) == PermitOffReason::kStale);
}

TEST_CASE("permit: a holding decision, or an enabling one with a reason set, is off") {
  BeamPermit p = qualified_permit();
  p.on_decision({1, 3, 2, false, kHoldOutOfWindow, 20 * kMs});
  CHECK(p.off_reason(21 * kMs) == PermitOffReason::kHeld);
  p.on_decision({1, 4, 2, true, kHoldNotArmed, 30 * kMs});  // inconsistent: the mask wins
  CHECK(p.off_reason(31 * kMs) == PermitOffReason::kHeld);
  p.on_decision({1, 5, 2, true, 1u << 30, 40 * kMs});  // a bit this build does not know
  CHECK_FALSE(p.permit(41 * kMs));
  p.on_decision(enable(6, 50, 1, 2));
  CHECK(p.permit(51 * kMs));
}

TEST_CASE("permit: duplicated and out-of-order decisions never turn it on") {
  BeamPermit p = qualified_permit();
  p.on_decision(enable(5, 20, 1, 2));
  p.on_decision({1, 6, 2, false, kHoldOutOfWindow, 50 * kMs});
  CHECK_FALSE(p.permit(60 * kMs));
  // A late copy of the enabling decision 5, and a duplicate of 6 as enabling: both refused.
  CHECK_FALSE(p.on_decision(enable(5, 70, 1, 2)));
  CHECK_FALSE(p.on_decision(enable(6, 80, 1, 2)));
  CHECK_FALSE(p.on_decision(enable(3, 90, 1, 2)));
  CHECK_FALSE(p.permit(95 * kMs));
  CHECK(p.rejected() == 3);
  CHECK(p.accepted() == 4);
  CHECK(p.on_decision(enable(7, 100, 1, 2)));
  CHECK(p.permit(100 * kMs));
}

TEST_CASE("permit: writer lost drops it at once; a restarted daemon is adopted once the old one is gone") {
  BeamPermit p = qualified_permit(1);
  CHECK(p.permit(11 * kMs));
  p.on_writer_alive(1, false);
  CHECK(p.off_reason(12 * kMs) == PermitOffReason::kWriterLost);
  // Old writer not alive: the new one (sequence from 1 again) is adopted, and holds until it
  // reports qualification after its first decision.
  CHECK(p.on_decision(enable(1, 20, 2)));
  CHECK(p.adopted_writer() == 2);
  CHECK(p.off_reason(20 * kMs) == PermitOffReason::kRequalifying);
  CHECK(p.on_decision(enable(2, 30, 2, 2)));
  CHECK(p.permit(30 * kMs));
  // The old one writes again: refused, a conflict.
  CHECK_FALSE(p.on_decision(enable(101, 40, 1, 2)));
  CHECK(p.off_reason(41 * kMs) == PermitOffReason::kConflict);
}

TEST_CASE("permit: a new writer is adopted only once the old one is silent past the deadline") {
  BeamPermit p = qualified_permit(1);
  CHECK_FALSE(p.on_decision(enable(1, 100, 2, 1)));  // writer 1 wrote 90 ms ago: still there
  CHECK(p.adopted_writer() == 1);
  p.on_decision(enable(3, 100, 1, 2));
  CHECK_FALSE(p.on_decision(enable(2, 200, 2, 2)));  // writer 1: 100 ms ago
  CHECK(p.on_decision(enable(3, 250, 2, 2)));        // writer 1: 150 ms ago, gone
  CHECK(p.adopted_writer() == 2);
  // Adopted with decision 3: its qualification since 2 predates that.
  CHECK(p.off_reason(251 * kMs) == PermitOffReason::kRequalifying);
}

TEST_CASE("permit: two writers for one room at once: off, and the second never masks the first") {
  BeamPermit p = qualified_permit(1);
  CHECK_FALSE(p.on_decision(enable(1, 20, 2, 1)));
  CHECK(p.off_reason(25 * kMs) == PermitOffReason::kConflict);
  // Writer 1 keeps writing: the conflict lasts ten deadlines (1.5 s) after writer 2's last
  // refused decision, so a writer that speaks in bursts opens no window.
  std::uint64_t seq = 3;
  std::int64_t t = 10;
  while (t < 1510) {
    p.on_decision(enable(seq++, t += 50, 1, 2));
    CHECK(p.off_reason(t * kMs) == PermitOffReason::kConflict);
    if (t == 710) CHECK_FALSE(p.on_decision(enable(2, 710, 2, 1)));  // a second burst: 1.5 s from here
  }
  while (t < 2210) {
    p.on_decision(enable(seq++, t += 50, 1, 2));
    CHECK(p.permit(t * kMs) == (t >= 2210));
  }
  // Writer 2 writes on while writer 1 falls silent: conflict, then writer 1 stale; writer 2 is
  // adopted only once writer 1 is gone, and then needs its own qualification.
  CHECK_FALSE(p.on_decision(enable(3, t + 10, 2, 1)));
  CHECK(p.on_decision(enable(4, t + 160, 2, 1)));
  CHECK(p.adopted_writer() == 2);
  for (std::uint64_t k = 5; k < 100; ++k) {
    p.on_decision(enable(k, t + 160 + 10 * static_cast<std::int64_t>(k), 2, 0));  // never qualified
    CHECK_FALSE(p.permit((t + 161 + 10 * static_cast<std::int64_t>(k)) * kMs));
  }
}

TEST_CASE("permit: liveliness of writers that never wrote for this room changes nothing") {
  BeamPermit p = qualified_permit(1);
  p.on_writer_alive(99, true);  // another room's daemon
  p.on_writer_alive(99, false);
  CHECK(p.permit(20 * kMs));
  p.on_writer_alive(1, false);
  p.on_writer_alive(99, true);  // another writer alive: the room's writer is still lost
  CHECK(p.off_reason(21 * kMs) == PermitOffReason::kWriterLost);
}

TEST_CASE("permit: after a silence past the deadline it comes back only on qualification after the silence") {
  BeamPermit p = qualified_permit(1);
  for (std::uint64_t seq = 3; seq <= 10; ++seq) p.on_decision(enable(seq, 10 * static_cast<std::int64_t>(seq), 1, 2));
  CHECK(p.permit(100 * kMs));
  // Silent from 100 ms (after decision 10) to 400 ms: a stalled daemon or a cut link.
  CHECK(p.off_reason(260 * kMs) == PermitOffReason::kStale);
  CHECK(p.on_decision(enable(11, 400, 1, 2)));  // qualified since 2: not after the silence
  CHECK(p.barrier_seq() == 10);
  CHECK(p.off_reason(400 * kMs) == PermitOffReason::kRequalifying);
  CHECK(p.on_decision(enable(12, 410, 1, 10)));
  CHECK(p.off_reason(410 * kMs) == PermitOffReason::kRequalifying);
  CHECK(p.on_decision(enable(13, 420, 1, 11)));
  CHECK(p.permit(420 * kMs));
  // A gap shorter than the deadline is no silence.
  CHECK(p.on_decision(enable(14, 560, 1, 11)));
  CHECK(p.permit(560 * kMs));
}

TEST_CASE("permit: liveliness lost and back within the deadline also needs re-qualification") {
  BeamPermit p = qualified_permit(1);
  p.on_decision(enable(3, 20, 1, 2));
  p.on_writer_alive(1, false);
  CHECK(p.on_decision(enable(4, 30, 1, 2)));  // writes again: alive again, but after a loss
  CHECK(p.off_reason(30 * kMs) == PermitOffReason::kRequalifying);
  CHECK(p.on_decision(enable(5, 40, 1, 4)));
  CHECK(p.permit(40 * kMs));
}

TEST_CASE("permit: lost liveliness events count as a lost writer") {
  BeamPermit p = qualified_permit(1);
  p.on_liveliness_unknown();
  CHECK(p.off_reason(11 * kMs) == PermitOffReason::kWriterLost);
  p.on_decision(enable(3, 20, 1, 2));
  CHECK(p.off_reason(20 * kMs) == PermitOffReason::kRequalifying);
}

TEST_CASE("permit: more writers than it tracks: the adopted one is never forgotten") {
  BeamPermit p = qualified_permit(1);
  for (std::uint64_t w = 2; w < 2 + 2 * BeamPermit::kMaxWriters; ++w)
    CHECK_FALSE(p.on_decision(enable(1, 20 + static_cast<std::int64_t>(w), w, 1)));
  CHECK(p.adopted_writer() == 1);
  CHECK(p.off_reason(60 * kMs) == PermitOffReason::kConflict);
  std::uint64_t seq = 3;
  for (std::int64_t t = 100; t <= 1600; t += 100) p.on_decision(enable(seq++, t, 1, 2));
  CHECK(p.permit(1600 * kMs));  // ten deadlines after the others' last decisions
}

TEST_CASE("permit: the deadline runs from when the decision was made, not from its receipt") {
  BeamPermit p = qualified_permit(1);                  // deadline 150 ms
  REQUIRE(p.on_decision(enable_aged(3, 20, 100, 2)));  // 100 ms on the way
  CHECK(p.permit(20 * kMs));
  CHECK(p.permit(69 * kMs));
  CHECK(p.off_reason(70 * kMs) == PermitOffReason::kDelayed);  // made 150 ms ago
  CHECK(p.newest_age_ns(70 * kMs) == 150 * kMs);
}

TEST_CASE("permit: a delay as long as the deadline holds for as long as it lasts, then re-qualification") {
  BeamPermit p = qualified_permit(1);
  std::uint64_t seq = 3;
  for (std::int64_t t = 20; t <= 100; t += 50) REQUIRE(p.on_decision(enable_aged(seq++, t, 1, 2)));
  CHECK(p.permit(100 * kMs));
  // From 100 ms every decision arrives 200 ms after it was made, for 5 s (longer than a
  // breathing cycle); the gate itself keeps reporting the old qualification.
  for (std::int64_t t = 300; t <= 5300; t += 50) {
    CHECK_FALSE(p.on_decision(enable_aged(seq++, t, 200, 2)));
    CHECK(p.off_reason(t * kMs) == PermitOffReason::kDelayed);
    CHECK(p.off_reason((t + 49) * kMs) == PermitOffReason::kDelayed);
  }
  CHECK(p.untimely() == 101);
  // The delay ends: fresh decisions, but the permit's last backed decision is 5 s old: the gate
  // must have re-qualified after it.
  CHECK(p.on_decision(enable_aged(seq++, 5350, 1, 2)));
  CHECK(p.off_reason(5350 * kMs) == PermitOffReason::kRequalifying);
  CHECK(p.on_decision(enable_aged(seq, 5400, 1, seq - 1)));
  CHECK(p.permit(5400 * kMs));
}

TEST_CASE("permit: a decision from this host's future beyond the clock tolerance is refused") {
  BeamPermit p = qualified_permit(1);                // tolerance 20 ms
  CHECK(p.on_decision(enable_aged(3, 20, -19, 2)));  // within: counts as made at its receipt
  CHECK(p.permit(20 * kMs));
  CHECK(p.off_reason(170 * kMs) == PermitOffReason::kStale);
  CHECK_FALSE(p.on_decision(enable_aged(4, 180, -21, 2)));
  CHECK(p.off_reason(180 * kMs) == PermitOffReason::kClockAhead);
  CHECK(p.off_reason(400 * kMs) == PermitOffReason::kStale);  // and silence once they stop
}

TEST_CASE("permit: a new writer whose decisions arrive too old is never adopted") {
  BeamPermit p;
  DecisionEvent old_first = enable(1, 10, 7, 0);
  old_first.age_at_receipt_ns = 150 * kMs;
  CHECK_FALSE(p.on_decision(old_first));
  CHECK(p.adopted_writer() == 0);
  CHECK(p.off_reason(11 * kMs) == PermitOffReason::kDelayed);  // says why nothing is accepted
  CHECK(p.off_reason(200 * kMs) == PermitOffReason::kNoDecision);
}
