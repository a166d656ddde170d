#include "core/gating/signal_predictor.hpp"

#include <algorithm>

namespace respgate {

void SignalPredictor::add(std::int64_t t_ns, double value) { samples_[count_++ % kCapacity] = Sample{t_ns, value}; }

double SignalPredictor::predict(double horizon_s) const {
  if (count_ == 0) return 0.0;
  const Sample& now = samples_[(count_ - 1) % kCapacity];
  if (horizon_s <= 0.0) return now.value;
  // Least-squares line through the samples of the slope window (times relative to now).
  double st = 0, sv = 0, stt = 0, stv = 0;
  int n = 0;
  const std::size_t available = std::min(count_, kCapacity);
  for (std::size_t k = 0; k < available; ++k) {
    const Sample& s = samples_[(count_ - 1 - k) % kCapacity];
    if (now.t_ns - s.t_ns > slope_window_ns_) break;
    const double t = static_cast<double>(s.t_ns - now.t_ns) * 1e-9;
    st += t, sv += s.value, stt += t * t, stv += t * s.value;
    ++n;
  }
  if (n < 3) return now.value;
  const double denom = n * stt - st * st;
  if (!(denom > 0.0)) return now.value;
  const double slope = (n * stv - st * sv) / denom;
  // From the newest sample: the fitted line's own value lags behind a curving breath.
  return now.value + slope * horizon_s;
}

}  // namespace respgate
