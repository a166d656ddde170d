#pragma once
// The noise of a surrogate signal, measured on the signal itself: from its second differences,
// which breathing (slow against the frame rate) hardly moves but white noise of standard
// deviation s spreads with standard deviation sqrt(6) s. A running mean of their magnitude
// (over about 64 samples) is robust enough that one spike does not dominate it; for Gaussian
// noise E|d2| = sqrt(6) sqrt(2 / pi) s. Breathing's own curvature adds a little at high rates
// and amplitudes, which only makes the thresholds built on it more cautious. Allocation-free.
#include <cmath>
#include <cstdint>

namespace respgate {

class NoiseEstimate {
 public:
  void add(double value) {
    if (!std::isfinite(value)) {
      restart();
      return;
    }
    if (have_ >= 2) {
      const double d2 = std::abs(value - 2.0 * x1_ + x2_);
      ++count_;
      const double weight = static_cast<double>(count_) < kWindow ? 1.0 / static_cast<double>(count_) : 1.0 / kWindow;
      mean_abs_d2_ += weight * (d2 - mean_abs_d2_);
    }
    x2_ = x1_;
    x1_ = value;
    if (have_ < 2) ++have_;
  }
  // The differences start again (a gap); what was learnt stays.
  void restart() { have_ = 0; }
  // Standard deviation of the noise, signal units; 0 before the first second difference.
  [[nodiscard]] double sigma() const { return mean_abs_d2_ / kAbsD2PerSigma; }

 private:
  static constexpr double kWindow = 64.0;
  static constexpr double kAbsD2PerSigma = 2.449489742783178 * 0.7978845608028654;  // sqrt(6) sqrt(2/pi)
  double x1_ = 0.0, x2_ = 0.0;
  int have_ = 0;
  std::uint64_t count_ = 0;
  double mean_abs_d2_ = 0.0;
};

}  // namespace respgate
