#pragma once
// Causal breathing-cycle detection on one surrogate signal, and the breathing phase.
//
// Extrema are confirmed with hysteresis: a running maximum becomes the end of inhale once the
// signal has fallen by the hysteresis below it; likewise a running minimum becomes the end of
// exhale. The thresholds follow the signal's own noise (NoiseEstimate) as well as its size, so
// a shallow breather is seen and noise does not make extrema:
//   hysteresis    = max(hysteresis_share * recent amplitude, noise_hysteresis_sigmas * noise)
//   min amplitude = max(min_amplitude, noise_amplitude_sigmas * noise)
// Each confirmed end of inhale completes a cycle: amplitude (end of inhale minus the end of
// exhale before it) and period, timed where the signal is steepest and its timing therefore
// sharpest, whatever the cycle's shape: from one rise through the middle between end of
// exhale and end of inhale to the next. An extremum's own time is poorly defined where the
// breath dwells (at end of exhale for most patients, at end of inhale for some): the end of
// inhale is timed at the middle of its plateau, the span around the maximum within half the
// hysteresis of it. Phase is 0 at end of inhale, as in 4-D CT, and grows linearly with time
// over the median period of the recent cycles, clamped below 1. Confirmation comes after the
// extremum, by the time the signal takes to cross the hysteresis: the detector is causal.
// Allocation-free.
#include <array>
#include <cstdint>

#include "core/gating/noise_estimate.hpp"
#include "core/gating/sample_history.hpp"

namespace respgate {

struct CycleDetectorParams {
  double min_amplitude = 0.3;      // smaller swings are not breaths (signal units), whatever the noise
  double hysteresis_share = 0.25;  // of the recent amplitude
  double min_period_s = 1.5;       // faster than 40/min is not breathing
  // In standard deviations of the measured noise. A running maximum of noise sits about 3
  // sigma above the signal: 6 sigma keep noise on a plateau from confirming an extremum; a
  // breath must swing 10 sigma.
  double noise_hysteresis_sigmas = 6.0;
  double noise_amplitude_sigmas = 10.0;

  bool operator==(const CycleDetectorParams&) const = default;
};

struct BreathingCycle {
  std::int64_t inhale_end_ns = 0;  // end of inhale that completed the cycle (its plateau's middle)
  std::int64_t rise_ns = 0;        // its rise through the middle between exhale and inhale end
  double inhale_end_value = 0.0;
  double exhale_end_value = 0.0;  // the end of exhale before it
  double period_s = 0.0;          // from the previous cycle's rise to this one's
  double amplitude = 0.0;         // inhale end minus exhale end
};

class CycleDetector {
 public:
  static constexpr std::size_t kRecentCycles = 8;  // the medians are over these

  explicit CycleDetector(CycleDetectorParams params = {}) : params_(params) {}

  // Feed one sample; returns true when it confirmed an end of inhale that completes a cycle
  // (then last_cycle() describes it).
  bool update(std::int64_t t_ns, double value);
  void reset() { *this = CycleDetector(params_); }
  // After a stall: forget the half cycle in progress and the last extrema, so that the next
  // completed cycle lies entirely on samples fed after this call; the medians of the recent
  // cycles (period, amplitude, end-exhale baseline) are kept. The detector then looks for an
  // end of exhale first: a stall that ended mid-exhale must not make its first sample an end
  // of inhale (the first cycle's period would be wrong). At worst the first sample becomes an
  // end of exhale, which only decides whether the next maximum is a breath: no completed
  // cycle uses it.
  void restart();

  [[nodiscard]] const BreathingCycle& last_cycle() const { return last_; }
  [[nodiscard]] std::size_t cycles() const { return count_; }
  // Median of the recent periods and amplitudes (0 before the first cycle).
  [[nodiscard]] double median_period_s() const;
  [[nodiscard]] double median_amplitude() const;
  // 0 at the last end of inhale, to 1 after a median period; NaN before two ends of inhale.
  [[nodiscard]] double phase(std::int64_t t_ns) const;
  [[nodiscard]] double rate_bpm() const;
  // Median of the recent ends of exhale (0 before the first): the end-exhale baseline.
  [[nodiscard]] double median_exhale_end() const;
  // Levels of the last confirmed ends of inhale and exhale.
  [[nodiscard]] double last_inhale_end() const { return peak_value_; }
  [[nodiscard]] double last_exhale_end() const { return trough_value_; }
  [[nodiscard]] bool rising() const { return rising_; }
  [[nodiscard]] std::int64_t last_inhale_end_ns() const { return peak_ns_; }
  // The rises of the last three breaths (see BreathingCycle::rise_ns; -1 while unknown).
  [[nodiscard]] std::int64_t last_rise_ns() const { return rise_ns_; }
  [[nodiscard]] std::int64_t previous_rise_ns() const { return previous_rise_ns_; }
  [[nodiscard]] std::int64_t earlier_rise_ns() const { return earlier_rise_ns_; }
  // The breath in progress, before its end of inhale is confirmed: when it rose through the
  // middle of a median breath above its end of exhale (-1 until it has). It anchors the
  // breath's phase as soon as the breath begins, so that a breath which comes early is
  // compared with the previous one at the same phase, not with its exhale.
  [[nodiscard]] std::int64_t current_rise_ns() const { return current_rise_ns_; }
  // Standard deviation of the signal's noise (signal units), and the thresholds built on it.
  [[nodiscard]] double noise_sigma() const { return noise_.sigma(); }
  [[nodiscard]] double hysteresis() const;
  [[nodiscard]] double min_amplitude() const;
  // The samples fed since the last restart (newest first).
  [[nodiscard]] const SampleHistory& history() const { return history_; }

 private:
  bool confirm_inhale_end(double value, std::int64_t t_ns);
  void time_first_rise();
  std::int64_t rise_through_ns(double level) const;
  std::int64_t plateau_middle_ns(double level) const;
  void time_current_rise(std::int64_t t_ns, double value);

  CycleDetectorParams params_;
  bool started_ = false;
  bool rising_ = true;    // looking for a maximum
  double extreme_ = 0.0;  // running extremum of the current half cycle
  std::int64_t extreme_ns_ = 0;
  double peak_value_ = 0.0, trough_value_ = 0.0;
  std::int64_t peak_ns_ = -1;
  bool have_trough_ = false;
  std::int64_t trough_ns_ = -1;
  std::int64_t rise_ns_ = -1, previous_rise_ns_ = -1, earlier_rise_ns_ = -1, current_rise_ns_ = -1;
  BreathingCycle last_{};
  std::array<double, kRecentCycles> periods_{}, amplitudes_{}, exhale_ends_{};
  std::size_t count_ = 0;
  NoiseEstimate noise_;
  SampleHistory history_;
};

}  // namespace respgate
