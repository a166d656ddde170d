#pragma once
// Latency compensation: the surrogate predicted a horizon ahead, so that the gate decides on
// where the breathing will be when the LINAC's beam actually switches.
//
// Prediction uses the breathing's own periodicity: the change the signal made over the same
// stretch of the previous cycle, x(t + h) ~ x(t) + [x(t - T + h) - x(t - T)] with T the
// median period; until a period is known, a linear extrapolation over the last 200 ms.
// Allocation-free.
#include <array>
#include <cstdint>

namespace respgate {

class SignalPredictor {
 public:
  void add(std::int64_t t_ns, double value);
  // The value expected horizon_s after the newest sample; the newest value when horizon_s <= 0
  // or too little history.
  [[nodiscard]] double predict(double horizon_s, double period_s) const;
  void reset() { count_ = 0; }

 private:
  struct Sample {
    std::int64_t t_ns;
    double value;
  };
  // The value at time t_ns, interpolated; false when t_ns is outside the history.
  bool value_at(std::int64_t t_ns, double& out) const;
  static constexpr std::size_t kCapacity = 2048;  // 40 s at 50 Hz: the longest period plus margin
  std::array<Sample, kCapacity> samples_{};
  std::size_t count_ = 0;
};

}  // namespace respgate
