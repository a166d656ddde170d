#include "core/signal_predictor.hpp"

#include <algorithm>

namespace respgate {

void SignalPredictor::add(std::int64_t t_ns, double value) { samples_[count_++ % kCapacity] = Sample{t_ns, value}; }

bool SignalPredictor::value_at(std::int64_t t_ns, double& out) const {
  const std::size_t n = std::min(count_, kCapacity);
  if (n < 2) return false;
  // Walk back from the newest sample (the stretch needed is at most a period).
  for (std::size_t k = 1; k < n; ++k) {
    const Sample& newer = samples_[(count_ - k) % kCapacity];
    const Sample& older = samples_[(count_ - k - 1) % kCapacity];
    if (older.t_ns <= t_ns && t_ns <= newer.t_ns) {
      const double span = static_cast<double>(newer.t_ns - older.t_ns);
      const double w = span > 0 ? static_cast<double>(t_ns - older.t_ns) / span : 0.0;
      out = older.value + w * (newer.value - older.value);
      return true;
    }
  }
  return false;
}

double SignalPredictor::predict(double horizon_s, double period_s) const {
  if (count_ == 0) return 0.0;
  const Sample& now = samples_[(count_ - 1) % kCapacity];
  if (horizon_s <= 0.0) return now.value;
  const auto h_ns = static_cast<std::int64_t>(horizon_s * 1e9);
  if (period_s > horizon_s) {
    const auto period_ns = static_cast<std::int64_t>(period_s * 1e9);
    double then = 0.0, then_ahead = 0.0;
    if (value_at(now.t_ns - period_ns, then) && value_at(now.t_ns - period_ns + h_ns, then_ahead))
      return now.value + (then_ahead - then);
  }
  double before = 0.0;
  constexpr std::int64_t kSlopeSpan_ns = 200'000'000;
  if (value_at(now.t_ns - kSlopeSpan_ns, before))
    return now.value + (now.value - before) * static_cast<double>(h_ns) / static_cast<double>(kSlopeSpan_ns);
  return now.value;
}

}  // namespace respgate
