#pragma once
// Latency compensation: the surrogate predicted a horizon ahead, so that the gate decides on
// where the breathing will be when the LINAC's beam actually switches.
//
// Prediction is a linear extrapolation from the newest sample with the least-squares slope of
// the last slope_window_s. On recorded breathing traces (a Varian RPM trace and 27 external-marker
// recordings) it beat predicting from the previous cycle (real cycles vary too much; see tests/eval/eval_prediction.cpp
// and the README's figures). Allocation-free.
#include <array>
#include <cstdint>

namespace respgate {

class SignalPredictor {
 public:
  explicit SignalPredictor(double slope_window_s = 0.2)
      : slope_window_ns_(static_cast<std::int64_t>(slope_window_s * 1e9)) {}
  void add(std::int64_t t_ns, double value);
  // The value expected horizon_s after the newest sample; the newest value when horizon_s <= 0
  // or with fewer than three samples in the slope window.
  [[nodiscard]] double predict(double horizon_s) const;
  void reset() { count_ = 0; }

 private:
  struct Sample {
    std::int64_t t_ns;
    double value;
  };
  static constexpr std::size_t kCapacity = 64;  // > slope window x frame rate
  std::int64_t slope_window_ns_;
  std::array<Sample, kCapacity> samples_{};
  std::size_t count_ = 0;
};

}  // namespace respgate
