#pragma once
// The first gate: an amplitude window on one region's signal, relative to a baseline.
//
// The baseline is the end-of-exhale level, estimated as the minimum of the signal over the
// last baseline_window_s (a sliding-window minimum: the exhale end of the last cycles).
// The gate holds while the window has not yet been filled once (learning). The beam is
// enabled only when no reason holds it: upstream reasons (no frame, no couch, ...), not
// armed, learning, low quality of the gating region, or the signal outside [lower, upper].
#include <array>
#include <cstdint>

#include "core/hold_reasons.hpp"

namespace respgate {

enum class GatingQuantity { kDisplacement, kVolume };

struct AmplitudeGateConfig {
  int region_index = 1;  // into the session's regions (1 = abdomen by default)
  GatingQuantity quantity = GatingQuantity::kDisplacement;
  double window_lower = -1.0;  // relative to the baseline, mm or ml
  double window_upper = 2.5;
  double baseline_window_s = 12.0;
  std::uint32_t min_region_points = 200;
};

struct GateInput {
  std::int64_t t_ns = 0;
  double signal = 0.0;  // surrogate value (NaN when not available)
  std::uint32_t region_points = 0;
  HoldMask upstream = 0;  // reasons decided before the gate
  bool armed = false;
};

struct GateOutput {
  bool beam_enable = false;
  HoldMask hold_reasons = 0;
  double relative_signal = 0.0;  // signal - baseline
  double baseline = 0.0;
};

class AmplitudeGate {
 public:
  explicit AmplitudeGate(const AmplitudeGateConfig& config) : config_(config) {}
  GateOutput update(const GateInput& in);
  void reset();
  [[nodiscard]] const AmplitudeGateConfig& config() const { return config_; }

 private:
  // Sliding-window minimum with a monotonic deque in a fixed ring (no allocation).
  static constexpr std::size_t kCapacity = 4096;  // > baseline window * frame rate
  struct Sample {
    std::int64_t t_ns;
    double value;
  };
  std::array<Sample, kCapacity> deque_{};
  std::size_t head_ = 0, size_ = 0;
  std::int64_t first_t_ns_ = -1;
  AmplitudeGateConfig config_;
};

}  // namespace respgate
