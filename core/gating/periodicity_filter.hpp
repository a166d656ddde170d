#pragma once
// The periodicity filter (as in the Varian RPM): holds the beam as soon as breathing turns
// irregular and releases it only after regular breathing is established again.
//   - a completed cycle whose period or amplitude departs from the reference by more than the
//     configured share is irregular; the reference is the first completed cycle, then follows
//     each regular cycle as an exponential average (0.7 old + 0.3 new), never an odd one;
//   - a sample far outside the expected course of the cycle (beyond the last ends of inhale
//     and exhale, or away from every value of the previous cycle within +-10% of a reference
//     period of the same phase, by more than outlier_share of the reference amplitude: a
//     cough, a movement) is irregular at once, in the same frame;
//   - no end of inhale for longer than max_period_factor reference periods is irregular (apnoea,
//     breath hold that was not planned);
//   - after anything irregular, required_regular_cycles regular cycles release the hold; if
//     breathing settled into a new regular pattern (that many cycles in a row that agree with
//     each other but not with the old reference), the new pattern becomes the reference.
// Until that many regular cycles have been seen at the start, the filter holds (learning).
// Allocation-free.
#include <array>
#include <cstdint>

#include "core/gating/breathing_cycles.hpp"

namespace respgate {

struct PeriodicityParams {
  double max_period_deviation = 0.3;     // share of the median period
  double max_amplitude_deviation = 0.3;  // share of the median amplitude
  double outlier_share = 0.5;            // of the median amplitude, beyond the cycle's extremes
  double max_period_factor = 2.0;        // an end of inhale overdue by this many periods
  int required_regular_cycles = 3;

  bool operator==(const PeriodicityParams&) const = default;
};

enum class Regularity { kLearning, kRegular, kIrregular };

class PeriodicityFilter {
 public:
  explicit PeriodicityFilter(PeriodicityParams params = {}) : params_(params) {}

  // After the cycle detector saw (t_ns, value); completed: update() of the detector said so.
  Regularity update(const CycleDetector& cycles, bool completed, std::int64_t t_ns, double value);
  [[nodiscard]] int regular_in_a_row() const { return regular_in_a_row_; }
  [[nodiscard]] bool ever_regular() const { return ever_regular_; }
  void reset() { *this = PeriodicityFilter(params_); }
  // After a stall: the samples before it are no guide to the course of the next cycle (they
  // are forgotten); the reference period and amplitude and the regularity state are kept.
  void restart() { history_count_ = 0; }

 private:
  PeriodicityParams params_;
  int regular_in_a_row_ = 0;
  bool ever_regular_ = false;
  bool irregular_ = false;
  double reference_period_s_ = 0.0, reference_amplitude_ = 0.0;  // medians of regular cycles
  int reference_count_ = 0;
  static constexpr std::size_t kRecent = 8;  // >= required_regular_cycles
  std::array<double, kRecent> recent_periods_{}, recent_amplitudes_{};
  std::size_t recent_count_ = 0;
  bool recent_agree() const;
  // Recent samples, to compare a sample with the same phase of the previous cycle.
  struct Sample {
    std::int64_t t_ns;
    double value;
  };
  static constexpr std::size_t kHistory = 1024;  // > the longest period (20 s) at 40 Hz
  std::array<Sample, kHistory> history_{};
  std::size_t history_count_ = 0;
};

}  // namespace respgate
