#pragma once
// Breathing cycles after Lujan et al. (1999): rise(phase) = a * cos^4(pi * phase), phase 0 =
// end of inhale, 0.5 = full exhale (rise 0), with a long flat exhale pause. Each cycle draws
// its own period and amplitude (relative sigma = variation, clipped at 2.5 sigma); the
// amplitude blends smoothly from one crest to the next, so the curve has no jumps.
#include <cstdint>
#include <random>

namespace respgate::sim {

struct BreathingSample {
  double rise = 0.0;   // relative to the nominal amplitude (1 = nominal crest), >= 0
  double phase = 0.0;  // [0, 1), 0 = end of inhale
};

class BreathingCycles {
 public:
  // The first cycle starts (end of inhale) at session time start_s.
  BreathingCycles(double rate_bpm, double variation, std::uint64_t seed, double start_s);

  // Times must not decrease from call to call (the cycles are generated on the way, no
  // allocation). Times before start_s give the start.
  BreathingSample sample(double t_s);

  // Upper bound of rise over all cycles.
  [[nodiscard]] static double max_rise(double variation);

 private:
  void begin_next_cycle();
  double draw_clipped_normal();

  std::mt19937_64 rng_;
  double nominal_period_s_;
  double variation_;
  double cycle_start_s_;
  double cycle_period_s_ = 0.0;
  double crest_now_ = 1.0;   // relative amplitude at this cycle's start
  double crest_next_ = 1.0;  // ... and at the next cycle's start
};

}  // namespace respgate::sim
