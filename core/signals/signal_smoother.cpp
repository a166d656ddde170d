#include "core/signals/signal_smoother.hpp"

#include <algorithm>
#include <cmath>

namespace respgate {

namespace {
// Running means over about this many frames, and no smoothing before this many frames.
constexpr double kSmootherBeta = 1.0 / 64.0;
constexpr std::uint32_t kSmootherWarmup = 16;
}  // namespace

double AdaptiveSmoother::update(double y, double k_min) {
  if (!std::isfinite(y)) {
    chain_ = 0;  // the differences start again after the gap
    return y;
  }
  if (n_ == 0) {
    x_ = s1_ = y;
    n_ = chain_ = 1;
    return y;
  }
  if (chain_ >= 1) {
    const double d1 = y - s1_;
    const double b1 = std::max(1.0 / static_cast<double>(n_), kSmootherBeta);
    d1_var_ += b1 * (d1 * d1 - d1_var_);
    if (chain_ >= 2) {
      // Second differences: the noise (variance 6 r for white noise) with hardly any of the
      // breathing; clipped, so that a cough does not pass for noise.
      const double d2 = y - 2.0 * s1_ + s2_;
      ++n2_;
      const double b2 = std::max(1.0 / static_cast<double>(n2_), kSmootherBeta);
      const double d2sq = n2_ > kSmootherWarmup ? std::min(d2 * d2, 16.0 * d2_var_) : d2 * d2;
      d2_var_ += b2 * (d2sq - d2_var_);
    }
  }
  s2_ = s1_;
  s1_ = y;
  ++chain_;
  ++n_;
  double k = 1.0;
  const double r = d2_var_ / 6.0;
  if (n2_ >= kSmootherWarmup && r > 0.0 && k_min < 1.0) {
    // The steady-state gain of a Kalman filter for a random walk (variance q per frame) seen
    // in white noise (variance r): the more the signal moves between frames against the
    // noise, the less it is smoothed.
    const double q = std::max(0.0, d1_var_ - 2.0 * r);
    const double lambda = q / r;
    k = std::clamp(0.5 * (-lambda + std::sqrt(lambda * lambda + 4.0 * lambda)), k_min, 1.0);
    // A step the filter does not expect (cough, patient or couch motion) passes at once:
    // innovation beyond 4 sigma of its steady-state variance r / (1 - k).
    const double innovation = y - x_;
    if (k < 1.0 && innovation * innovation > 16.0 * r / (1.0 - k)) k = 1.0;
  }
  gain_ = k;
  x_ += k * (y - x_);
  return x_;
}

}  // namespace respgate
