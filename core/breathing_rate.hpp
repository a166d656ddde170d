#pragma once
// Breathing rate from one signal, causally: upward crossings of the signal through its slow
// mean (with hysteresis, so noise does not make crossings) mark cycles; the rate is 60 over
// the mean of the last periods. The hysteresis follows the signal's own spread (half its
// running RMS about the mean, at least min_hysteresis), so it suits mm and ml alike.
// Allocation-free.
#include <array>
#include <cstdint>

namespace respgate {

class BreathingRateEstimator {
 public:
  // min_hysteresis: in the signal's unit; mean_time_constant_s: of the slow mean and RMS.
  explicit BreathingRateEstimator(double min_hysteresis = 0.2, double mean_time_constant_s = 8.0)
      : hysteresis_(min_hysteresis), tau_s_(mean_time_constant_s) {}
  void update(std::int64_t t_ns, double value);
  // Breaths per minute; 0 while fewer than two cycles have been seen.
  [[nodiscard]] double rate_bpm() const;
  void reset();

 private:
  static constexpr std::size_t kPeriods = 4;
  double hysteresis_;
  double tau_s_;
  bool have_mean_ = false;
  double mean_ = 0.0;
  double mean_square_ = 0.0;  // of (value - mean)
  std::int64_t last_t_ns_ = 0;
  bool below_ = true;
  std::int64_t last_crossing_ns_ = -1;
  std::array<double, kPeriods> periods_s_{};
  std::size_t period_count_ = 0;
};

}  // namespace respgate
