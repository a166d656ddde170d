// The adaptive smoother of the region signals on its own: a constant passes unchanged, white
// noise is smoothed (no more than the gain bound allows), a ramp lags at most max_lag frames,
// a step beyond 4 sigma passes at once, NaN passes as NaN.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "core/signals/signal_smoother.hpp"

using namespace respgate;

namespace {
constexpr double kMaxLagFrames = 1.5;
constexpr double kMinGain = 1.0 / (1.0 + kMaxLagFrames);
}  // namespace

TEST_CASE("smoother: a constant passes unchanged") {
  AdaptiveSmoother s;
  for (int k = 0; k < 200; ++k) CHECK(s.update(3.25, kMinGain) == 3.25);
}

TEST_CASE("smoother: white noise is smoothed, with the gain at its lower bound") {
  AdaptiveSmoother s;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  double in2 = 0.0, out2 = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double y = noise(rng);
    const double x = s.update(y, kMinGain);
    if (k >= 200) {
      in2 += y * y;
      out2 += x * x;
    }
  }
  CHECK(s.gain() >= kMinGain - 1e-12);
  CHECK(out2 < 0.7 * in2);  // k = 0.4: the variance k / (2 - k) of the input's
}

TEST_CASE("smoother: a clean ramp lags by at most max_lag frames") {
  AdaptiveSmoother s;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  double lag = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double y = 0.5 * k + noise(rng);
    const double x = s.update(y, kMinGain);
    if (k > 100) lag = std::max(lag, (0.5 * k - x) / 0.5);
  }
  CHECK(lag <= kMaxLagFrames + 0.1);
}

TEST_CASE("smoother: a step beyond 4 sigma passes at once; NaN passes and restarts") {
  AdaptiveSmoother s;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (int k = 0; k < 300; ++k) s.update(noise(rng), kMinGain);
  CHECK(s.update(10.0, kMinGain) == 10.0);
  CHECK(s.gain() == 1.0);
  CHECK(std::isnan(s.update(std::nan(""), kMinGain)));
  CHECK(s.update(10.0, kMinGain) == Approx(10.0).margin(1e-9));  // no difference across the gap
}

TEST_CASE("smoother: no smoothing with max_lag 0 (k_min 1)") {
  AdaptiveSmoother s;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    const double y = noise(rng);
    CHECK(s.update(y, 1.0) == Approx(y).margin(1e-12));
  }
}
