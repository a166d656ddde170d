#include "drivers/sim/breathing_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "drivers/sim/sim_random.hpp"

namespace respgate::sim {
namespace {
constexpr double kClipSigma = 2.5;
}

BreathingCycles::BreathingCycles(double rate_bpm, double variation, std::uint64_t seed, double start_s)
    : rng_(splitmix64(seed ^ 0x62726561746865ULL)),  // own stream, independent of pixel noise
      nominal_period_s_(60.0 / rate_bpm),
      variation_(variation),
      cycle_start_s_(start_s) {
  cycle_period_s_ = nominal_period_s_ * (1.0 + variation_ * draw_clipped_normal());
  crest_now_ = std::max(0.0, 1.0 + variation_ * draw_clipped_normal());
  crest_next_ = std::max(0.0, 1.0 + variation_ * draw_clipped_normal());
}

double BreathingCycles::max_rise(double variation) { return 1.0 + kClipSigma * variation; }

double BreathingCycles::draw_clipped_normal() { return std::clamp(normal_pair(rng_).first, -kClipSigma, kClipSigma); }

void BreathingCycles::begin_next_cycle() {
  cycle_start_s_ += cycle_period_s_;
  cycle_period_s_ = nominal_period_s_ * (1.0 + variation_ * draw_clipped_normal());
  crest_now_ = crest_next_;
  crest_next_ = std::max(0.0, 1.0 + variation_ * draw_clipped_normal());
}

BreathingSample BreathingCycles::sample(double t_s) {
  while (t_s >= cycle_start_s_ + cycle_period_s_) begin_next_cycle();
  const double phase = std::clamp((t_s - cycle_start_s_) / cycle_period_s_, 0.0, std::nextafter(1.0, 0.0));
  // Cosine blend: the amplitude has zero slope at each crest, like cos^4 itself.
  const double blend = 0.5 * (1.0 - std::cos(std::numbers::pi * phase));
  const double crest = crest_now_ + (crest_next_ - crest_now_) * blend;
  const double c = std::cos(std::numbers::pi * phase);
  const double c2 = c * c;
  return {crest * c2 * c2, phase};
}

}  // namespace respgate::sim
