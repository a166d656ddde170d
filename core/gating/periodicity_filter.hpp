#pragma once
// The periodicity filter (as in the Varian RPM): holds the beam as soon as breathing turns
// irregular and releases it only after regular breathing is established again.
//   - the reference is the first completed cycle, then follows each regular cycle as an
//     exponential average (0.7 old + 0.3 new), never an odd one;
//   - a sample far outside the expected course of the cycle (beyond the last ends of inhale
//     and exhale, or away from every value both of the last two cycles took around the same
//     phase, by more than the outlier margin: a cough, a movement) is irregular at once, in
//     the same frame. The same phase is the same time after the breath's rise (CycleDetector:
//     the rise through the middle of the breath, sharply timed; the breath rising now once it
//     is past its middle, so an early breath is matched with the previous rise) as after an
//     earlier rise, within phase_tolerance of a period plus phase_drift of the time since the
//     rise: regular breathing stretches and shrinks a little from cycle to cycle, and the
//     further into the cycle, the more the phases drift apart. Two cycles, so that one odd
//     cycle does not make the next look off course. The margin is outlier_share of the
//     reference amplitude, and at least noise_outlier_sigmas of the signal's measured noise;
//   - a sample that moved farther in the last steep_span_s than steepness_factor times the
//     steepest such move of the reference cycles (and than noise_outlier_sigmas of the noise)
//     is irregular at once: a cough or a jolt is faster than any breath, wherever in the
//     cycle it falls;
//   - a completed cycle whose period or amplitude departs from the reference by more than the
//     configured share (the amplitude: or noise_deviation_sigmas of the noise, if more) is
//     irregular;
//   - no end of inhale for longer than max_period_factor reference periods is irregular (apnoea,
//     breath hold that was not planned);
//   - after a single odd cycle in an established pattern, cycles_after_odd_cycle regular
//     cycles release the hold (the pattern goes on; the window still judges every sample);
//   - after anything else irregular, required_regular_cycles regular cycles release it; if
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
  // After a single odd cycle (period or amplitude) in an established pattern, this many
  // regular cycles release the hold; after anything else, required_regular_cycles.
  int cycles_after_odd_cycle = 1;
  double noise_outlier_sigmas = 6.0;    // the outlier margin, at least, in noise sigmas
  double noise_deviation_sigmas = 4.0;  // a cycle's amplitude may depart this much at least
  double phase_tolerance = 0.1;         // of the reference period, around the same phase
  double phase_drift = 0.05;            // of the time since the cycle's rise, on top
  double steepness_factor = 2.0;        // times the reference cycles' steepest move
  double steep_span_s = 0.25;           // over which a move is measured

  bool operator==(const PeriodicityParams&) const = default;
};

enum class Regularity { kLearning, kRegular, kIrregular };

// Why the filter last judged the breathing irregular.
enum class IrregularCause {
  kNone,
  kBeyondExtremes,  // a sample beyond the last ends of inhale or exhale by the outlier margin
  kOffCourse,       // a sample away from the previous cycle at the same phase
  kOverdue,         // no end of inhale for max_period_factor periods
  kOddPeriod,       // a completed cycle's period
  kOddAmplitude,    // a completed cycle's amplitude
  kTooSteep,        // a sample moved faster than any reference breath
};
const char* irregular_cause_name(IrregularCause cause);

class PeriodicityFilter {
 public:
  explicit PeriodicityFilter(PeriodicityParams params = {}) : params_(params) {}

  // After the cycle detector saw (t_ns, value); completed: update() of the detector said so.
  Regularity update(const CycleDetector& cycles, bool completed, std::int64_t t_ns, double value);
  [[nodiscard]] int regular_in_a_row() const { return regular_in_a_row_; }
  [[nodiscard]] bool ever_regular() const { return ever_regular_; }
  [[nodiscard]] IrregularCause last_irregular_cause() const { return cause_; }
  void reset() { *this = PeriodicityFilter(params_); }

 private:
  bool beyond_extremes(const CycleDetector& cycles, double value, double margin) const;
  bool off_course(const CycleDetector& cycles, std::int64_t t_ns, double value, double margin) const;
  bool too_steep(const CycleDetector& cycles, std::int64_t t_ns, double value) const;
  bool regular_cycle(const BreathingCycle& c, double noise_sigma) const;
  double cycle_steepest_move(const CycleDetector& cycles) const;
  void judge_cycle(const CycleDetector& cycles);
  void mark_irregular(IrregularCause cause, int cycles_to_release);

  PeriodicityParams params_;
  IrregularCause cause_ = IrregularCause::kNone;
  int regular_in_a_row_ = 0;
  int cycles_to_release_ = 0;  // regular cycles in a row that end the present hold
  bool ever_regular_ = false;
  bool irregular_ = false;
  double reference_period_s_ = 0.0, reference_amplitude_ = 0.0;  // averages of regular cycles
  double reference_steepest_ = 0.0;  // the steepest move over steep_span_s, averaged likewise
  int reference_count_ = 0;
  static constexpr std::size_t kRecent = 8;  // >= required_regular_cycles
  std::array<double, kRecent> recent_periods_{}, recent_amplitudes_{};
  std::size_t recent_count_ = 0;
  bool recent_agree(double noise_sigma) const;
};

}  // namespace respgate
