#pragma once
// A deep-inspiration breath-hold (DIBH) session for the phantom (PhantomConfig::waveform), in mm
// above full exhale:
//   free breathing (free_breathing_s: the gate learns the end-exhale baseline), then
//   regular_holds holds at hold_level_mm for hold_s, each with free breathing after it,
//   one hold that drifts down out of the band (drift_mm_per_s, for hold_s),
//   one hold longer than the gate's maximum (long_hold_s), and free breathing to the end.
// Free breathing is cos^4 cycles of free_amplitude_mm at rate_bpm, whole cycles from full
// exhale to full exhale; the breath in and out of a hold are half-cosine ramps of ramp_s.
// Deterministic: the same parameters give the same waveform. hold_windows() gives each hold's
// plateau (start and end of the held level, session time) for comparisons with the truth.
#include <vector>

#include "drivers/sim/breathing_waveform.hpp"

namespace respgate {

struct BreathHoldSession {
  double free_breathing_s = 40.0;
  double free_amplitude_mm = 5.0;
  double rate_bpm = 15.0;
  double hold_level_mm = 10.0;
  double hold_s = 20.0;
  int regular_holds = 3;
  double breathing_between_s = 16.0;
  double drift_mm_per_s = -0.25;  // the drifting hold: from the level, this much per second
  double long_hold_s = 35.0;
  double ramp_s = 2.0;
  double sample_period_s = 0.01;
};

struct HoldPlateau {
  double start_s = 0.0, end_s = 0.0;
  double drift_mm_per_s = 0.0;
};

// Throws std::invalid_argument naming a parameter out of range.
[[nodiscard]] BreathingWaveform breath_hold_session_waveform(const BreathHoldSession& params);
[[nodiscard]] std::vector<HoldPlateau> hold_plateaus(const BreathHoldSession& params);
[[nodiscard]] double breath_hold_session_duration_s(const BreathHoldSession& params);

// The phantom's abdomen: how far its mean surface (the volume change over its couch-plane
// area) rises per mm of its crest.
[[nodiscard]] double abdomen_mean_rise_per_crest();
// The abdomen's displacement as the pipeline measures it on the phantom (default size and
// regions) per mm of that mean rise: measured, the least-squares gain over free breathing that
// test_breath_hold_phantom prints (1.32 .. 1.35 over its phases); the test fails when it
// departs from this by more than 5 %.
inline constexpr double kAbdomenSurrogatePerMeanRise = 1.33;
// The session as PhantomConfig::waveform for a phantom whose abdomen crest rises
// abdomen_amplitude_mm per unit: the abdomen's displacement, the default surrogate, then
// follows the session's levels in mm (holds at +10 mm in a band of +8 .. +12 mm).
[[nodiscard]] BreathingWaveform breath_hold_phantom_waveform(const BreathHoldSession& params,
                                                             double abdomen_amplitude_mm);

}  // namespace respgate
