#pragma once
// Synthetic breathing waveforms for the phantom (PhantomConfig::waveform), in mm, with the
// cycle shapes of Lujan et al. (1999) and their mirror image:
//   dwell at end-exhale (the usual):  rise = a * cos^(2n)(pi * phase)
//   dwell at end-inhale:              rise = a * (1 - sin^(2n)(pi * phase))
// phase 0 = end of inhale (rise a), 0.5 = full exhale (rise 0); n = shape_n (2: cos^4). Each
// cycle draws its own period and crest amplitude, relative sigma = variation, clipped at 2.5
// sigma; the amplitude blends smoothly from crest to crest (as drivers/sim/breathing_model).
// The same parameters and seed give the same waveform.
#include <cstdint>

#include "drivers/sim/breathing_waveform.hpp"

namespace respgate {

enum class BreathingDwell { kEndExhale, kEndInhale };

struct SyntheticBreathing {
  double amplitude_mm = 10.0;  // nominal crest above full exhale
  double rate_bpm = 15.0;
  BreathingDwell dwell = BreathingDwell::kEndExhale;
  int shape_n = 2;
  double variation = 0.08;  // relative cycle-to-cycle sigma of period and amplitude
  std::uint64_t seed = 1;
  double duration_s = 90.0;
  double sample_period_s = 0.01;
};

// Throws std::invalid_argument naming the parameter out of range.
[[nodiscard]] BreathingWaveform synthetic_waveform(const SyntheticBreathing& params);

}  // namespace respgate
