#pragma once
// Causal breathing-cycle detection on one surrogate signal, and the breathing phase.
//
// Extrema are confirmed with hysteresis: a running maximum becomes the end of inhale once the
// signal has fallen by the hysteresis below it; likewise a running minimum becomes the end of
// exhale. The hysteresis is a share of the recent cycle amplitude (at least min_amplitude's
// share), so noise does not make extrema. Each confirmed end of inhale completes a cycle:
// period (end of inhale to end of inhale) and amplitude (end of inhale minus the end of exhale
// before it). Phase is 0 at end of inhale, as in 4-D CT, and grows linearly with time over the
// median period of the recent cycles, clamped below 1. Confirmation comes after the extremum,
// by the time the signal takes to cross the hysteresis: the detector is causal.
// Allocation-free.
#include <array>
#include <cstdint>

namespace respgate {

struct CycleDetectorParams {
  double min_amplitude = 1.0;      // smaller swings are not breaths (signal units)
  double hysteresis_share = 0.25;  // of the recent amplitude
  double min_period_s = 1.5;       // faster than 40/min is not breathing

  bool operator==(const CycleDetectorParams&) const = default;
};

struct BreathingCycle {
  std::int64_t inhale_end_ns = 0;  // end of inhale that completed the cycle
  double inhale_end_value = 0.0;
  double exhale_end_value = 0.0;  // the end of exhale before it
  double period_s = 0.0;          // from the previous end of inhale
  double amplitude = 0.0;         // inhale end minus exhale end
};

class CycleDetector {
 public:
  static constexpr std::size_t kHistory = 8;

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

 private:
  double hysteresis() const;

  CycleDetectorParams params_;
  bool started_ = false;
  bool rising_ = true;    // looking for a maximum
  double extreme_ = 0.0;  // running extremum of the current half cycle
  std::int64_t extreme_ns_ = 0;
  double peak_value_ = 0.0, trough_value_ = 0.0;
  std::int64_t peak_ns_ = -1;
  bool have_trough_ = false;
  BreathingCycle last_{};
  std::array<double, kHistory> periods_{}, amplitudes_{}, exhale_ends_{};
  std::size_t count_ = 0;
};

}  // namespace respgate
