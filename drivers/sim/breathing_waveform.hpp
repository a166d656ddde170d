#pragma once
// A breathing waveform the phantom plays instead of its built-in cycles (PhantomConfig::
// waveform): the rise of the surface over session time, sampled every sample_period_s.
// Units: rise in multiples of the region's amplitude: the phantom's thorax rises by
// thorax_amplitude_mm * rise(t), its abdomen by abdomen_amplitude_mm * rise(t - abdomen_lag_s);
// with abdomen_amplitude_mm = 1 a waveform in mm plays at its own size on the abdomen.
// Between samples the rise is interpolated linearly; before the first sample it is the first,
// after the last the last (the patient stops breathing). Rises are >= 0 (0 = full exhale),
// as the phantom's surface only rises above its exhaled shape.
#include <string>
#include <vector>

namespace respgate {

struct BreathingWaveform {
  double sample_period_s = 0.05;
  std::vector<double> rise;  // >= 0, finite

  [[nodiscard]] double at(double t_s) const;
  [[nodiscard]] double max_rise() const;
  [[nodiscard]] double duration_s() const;
  // Empty string when usable, otherwise what is wrong ("waveform: no samples", ...).
  [[nodiscard]] std::string problem() const;
};

// Resamples an irregularly timed trace (times increasing) by linear interpolation onto a grid
// of period_s from its first time, and shifts it so that its minimum is 0 (the phantom's full
// exhale). Throws std::invalid_argument for fewer than two samples, unequal lengths, times
// that do not increase, non-finite values or a period <= 0.
[[nodiscard]] BreathingWaveform resample_waveform(const std::vector<double>& t_s, const std::vector<double>& value,
                                                  double period_s);

}  // namespace respgate
