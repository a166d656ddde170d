#pragma once
// Adaptive causal smoothing of one region signal (see region_signals.hpp, "Smoothing"):
// x += k (y - x), k the steady-state gain of a Kalman filter for a random walk in white noise,
// both variances estimated from the signal's own first and second differences; k >= k_min; a
// step beyond 4 sigma of the filter's expectation passes at once.
#include <cstdint>

namespace respgate {

class AdaptiveSmoother {
 public:
  // The smoothed value of y (NaN passes as NaN and restarts the differences).
  double update(double y, double k_min);
  [[nodiscard]] double gain() const { return gain_; }  // of the last update

 private:
  double x_ = 0, s1_ = 0, s2_ = 0;  // output; the last two inputs
  double d1_var_ = 0, d2_var_ = 0;  // of first and second differences of the input
  std::uint32_t n_ = 0, n2_ = 0, chain_ = 0;
  double gain_ = 1.0;
};

}  // namespace respgate
