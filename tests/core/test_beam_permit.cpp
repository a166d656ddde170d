#include <catch2/catch.hpp>

#include "core/beam_permit.hpp"

using namespace respgate;

namespace {
constexpr std::int64_t kMs = 1'000'000;
DecisionEvent enable(std::uint64_t seq, std::int64_t at_ms, std::uint64_t writer = 1) {
  return {writer, seq, true, 0, at_ms * kMs};
}
}  // namespace

TEST_CASE("permit: on only for a fresh enabling decision, off at the deadline") {
  BeamPermit p;  // deadline 150 ms
  CHECK(p.off_reason(0) == PermitOffReason::kNoDecision);
  REQUIRE(p.on_decision(enable(1, 0)));
  CHECK(p.permit(10 * kMs));
  CHECK(p.permit(149 * kMs));
  CHECK(p.off_reason(150 * kMs) == PermitOffReason::kStale);
  REQUIRE(p.on_decision(enable(2, 200)));
  CHECK(p.permit(200 * kMs));
}

TEST_CASE("permit: a holding decision, or an enabling one with a reason set, is off") {
  BeamPermit p;
  p.on_decision({1, 1, false, kHoldOutOfWindow, 0});
  CHECK(p.off_reason(1) == PermitOffReason::kHeld);
  p.on_decision({1, 2, true, kHoldNotArmed, 10 * kMs});  // inconsistent: the mask wins
  CHECK(p.off_reason(11 * kMs) == PermitOffReason::kHeld);
  p.on_decision({1, 3, true, 1u << 30, 20 * kMs});  // a bit this build does not know
  CHECK_FALSE(p.permit(21 * kMs));
}

TEST_CASE("permit: duplicated and out-of-order decisions never turn it on") {
  BeamPermit p;
  p.on_decision(enable(5, 0));
  p.on_decision({1, 6, false, kHoldOutOfWindow, 50 * kMs});
  CHECK_FALSE(p.permit(60 * kMs));
  // A late copy of the enabling decision 5, and a duplicate of 6 as enabling: both refused.
  CHECK_FALSE(p.on_decision(enable(5, 70)));
  CHECK_FALSE(p.on_decision(enable(6, 80)));
  CHECK_FALSE(p.on_decision(enable(3, 90)));
  CHECK_FALSE(p.permit(95 * kMs));
  CHECK(p.rejected() == 3);
  CHECK(p.on_decision(enable(7, 100)));
  CHECK(p.permit(100 * kMs));
}

TEST_CASE("permit: writer lost drops it at once; a restarted daemon is adopted once the old one is gone") {
  BeamPermit p;
  p.on_decision(enable(100, 0, 1));
  CHECK(p.permit(1 * kMs));
  p.on_writer_alive(1, false);
  CHECK(p.off_reason(2 * kMs) == PermitOffReason::kWriterLost);
  // Old writer not alive: the new one (sequence from 1 again) is adopted.
  CHECK(p.on_decision(enable(1, 10, 2)));
  CHECK(p.permit(10 * kMs));
}

TEST_CASE("permit: two writers for one room at once: off") {
  BeamPermit p;
  p.on_decision(enable(10, 0, 1));
  CHECK_FALSE(p.on_decision(enable(1, 20, 2)));
  CHECK(p.off_reason(25 * kMs) == PermitOffReason::kConflict);
  // Writer 1 keeps writing: still conflicting while writer 2 was seen within the deadline.
  p.on_decision(enable(11, 50, 1));
  CHECK_FALSE(p.permit(60 * kMs));
  p.on_decision(enable(12, 200, 1));
  CHECK(p.permit(200 * kMs));
}
