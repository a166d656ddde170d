#pragma once
// Sample factories for the ipc tests.
#include "ipc/topics.hpp"

#include <cstdint>
#include <string_view>

namespace respgate::ipc::test {

inline respgate_v1_GatingDecision make_decision(std::string_view room, uint64_t decision_seq) {
  respgate_v1_GatingDecision d{};
  copy_bounded(d.room_id, room);
  d.frame_seq = 1000 + decision_seq;
  d.capture_ns = 5'000'000'000 + static_cast<int64_t>(decision_seq) * 50'000'000;
  d.decision_ns = d.capture_ns + 12'000'000;
  d.decision_utc_ns = 1'700'000'000'000'000'000 + d.decision_ns;
  d.decision_seq = decision_seq;
  d.beam_enable = false;
  d.hold_reasons = respgate_v1_HOLD_NOT_ARMED | respgate_v1_HOLD_OUT_OF_WINDOW;
  copy_bounded(d.gating_region, "abdomen");
  copy_bounded(d.gating_quantity, "displacement_mm");
  d.gating_signal = 3.25f;
  d.window_lower = -1.0f;
  d.window_upper = 2.5f;
  return d;
}

}  // namespace respgate::ipc::test
