#pragma once
// The gate: a state machine that turns one surrogate signal into a beam decision per frame.
//
//   every frame:  surrogate -> cycle detector -> periodicity filter -> baseline, phase
//                 -> prediction (latency compensation) -> window test -> decision
//
// States (Gate::state()):
//   kLearning   fewer than `periodicity.required_regular_cycles` regular cycles seen since
//               the start or a reset: hold (learning);
//   kIrregular  the periodicity filter found irregular breathing: hold (irregular) until it
//               sees N regular cycles again;
//   kTracking   breathing is regular: the beam follows the window.
// Re-qualification (requalify()): after a stall longer than the frame timeout the gate has not
// seen the patient for a while. It then holds (requalifying) until it has seen a complete
// cycle, end of inhale to end of inhale, on samples fed after the stall, and the periodicity
// filter judged it regular; the learned cycle medians, the reference baseline and the
// filter's reference pattern are kept. GateOutput::qualified says whether the gate is
// qualified on this frame: breathing regular (tracking), the surrogate usable on a fresh
// frame, not re-qualifying; holds that do not question the breathing (not armed, out of
// window, baseline drift, ...) do not break it.
// Reasons, each its own bit (core/gating/hold_reasons.hpp), are or-ed: upstream reasons from the
// pipeline and daemon (no frame, no couch, ...), not armed, low quality (no surrogate value
// or too few points), learning, irregular, baseline drift, out of window. The beam is enabled
// only when the mask is empty.
//
// Baseline: the median of the ends of exhale of the current run of regular breathing (the
// cycles since the periodicity filter last found it irregular, at most the detector's recent
// cycles): after a cough, a shift or a change of breathing, cycles from before it are no
// guide to where end of exhale lies now. The reference baseline is fixed when tracking starts
// (and by reset_baseline()); a baseline that drifts from it by more than max_baseline_drift
// holds (the patient has moved).
// Amplitude gating: the (predicted) signal relative to the baseline must lie in the window,
// in signal units or in percent of the recent amplitude; entering needs the window shrunk by
// the hysteresis, leaving needs it widened by the hysteresis, so noise at an edge does not
// chatter the beam. Phase gating: the phase (0 = end of inhale, as in 4-D CT) must lie in
// [phase_lower, phase_upper] (a window across 1 -> 0 is allowed with lower > upper).
// Breath-hold gating (core/gating/breath_hold.hpp): the level relative to the reference
// baseline (learned in free breathing: until then it holds with no_baseline) must be settled
// in the target band; learning and irregular breathing do not hold in this mode (a breath hold
// is no regular cycle), the baseline drift, upstream reasons and arming do. Qualified means
// settled in the band; after a stall it holds (requalifying) until a hold has settled again
// on fresh frames.
#include <array>
#include <cstdint>

#include "core/gating/breath_hold.hpp"
#include "core/gating/breathing_cycles.hpp"
#include "core/gating/hold_reasons.hpp"
#include "core/gating/periodicity_filter.hpp"
#include "core/gating/signal_predictor.hpp"

namespace respgate {

enum class GateMode { kAmplitude, kPhase, kBreathHold };
enum class GatingQuantity { kDisplacement, kVolume };
enum class WindowUnit { kSignal, kPercentOfAmplitude };

struct GateConfig {
  // The surrogate: a region's displacement or volume (the pipeline picks the value).
  int region_index = 1;  // into the session's regions (1 = abdomen by default)
  GatingQuantity quantity = GatingQuantity::kDisplacement;
  GateMode mode = GateMode::kAmplitude;
  WindowUnit window_unit = WindowUnit::kSignal;
  double window_lower = -1.0;  // relative to the baseline
  double window_upper = 2.5;
  double hysteresis = 0.2;    // same unit as the window
  double phase_lower = 0.35;  // phase window (0..1)
  double phase_upper = 0.65;
  double max_baseline_drift = 3.0;  // signal units
  double prediction_horizon_s = 0.0;
  std::uint32_t min_region_points = 200;
  CycleDetectorParams cycles;
  PeriodicityParams periodicity;
  BreathHoldParams breath_hold;

  bool operator==(const GateConfig&) const = default;
};

struct GateInput {
  std::int64_t t_ns = 0;
  double signal = 0.0;  // surrogate value (NaN when not available)
  std::uint32_t region_points = 0;
  HoldMask upstream = 0;  // reasons decided before the gate
  bool armed = false;
};

struct GateOutput {
  bool beam_enable = false;
  HoldMask hold_reasons = 0;
  double relative_signal = 0.0;  // (predicted) signal - baseline; NaN when unknown
  double baseline = 0.0;
  double phase = 0.0;  // NaN when unknown
  double rate_bpm = 0.0;
  double predicted = 0.0;        // the surrogate predicted prediction_horizon_s ahead
  bool qualified = false;        // see requalify() above
  bool cycle_completed = false;  // this frame completed a breathing cycle while qualified
  BreathHoldOutput breath_hold;  // breath-hold mode only (default otherwise)
};

class Gate {
 public:
  enum class State { kLearning, kIrregular, kTracking };

  explicit Gate(const GateConfig& config)
      : config_(config), cycles_(config.cycles), periodicity_(config.periodicity), breath_hold_(config.breath_hold) {}
  GateOutput update(const GateInput& in);
  void reset();           // forget everything: learning again
  void reset_baseline();  // the next baseline becomes the reference (after a couch shift)
  // A stall longer than the frame timeout: hold with kHoldRequalifying until a complete
  // regular cycle on samples after this call (see above). Allocation-free.
  void requalify();
  [[nodiscard]] bool requalifying() const { return requalifying_; }
  // Parameter changes (operator commands, applied between frames).
  // Each returns false and changes nothing when the values are invalid. None allocates.
  // Amplitude window (GateConfig::window_unit), lower < upper, finite; switches to amplitude
  // gating; the beam must enter the new window through its inner (hysteresis) edge again.
  bool set_amplitude_window(double lower, double upper);
  // Phase window in 0..1, lower != upper (lower > upper: across end of inhale); switches to
  // phase gating.
  bool set_phase_window(double lower, double upper);
  // Breath-hold band relative to the baseline, lower < upper, finite; switches to breath-hold
  // gating; the level must settle in the new band again.
  bool set_breath_hold_band(double lower, double upper);
  // The next stable hold (or the current one) sets the band (BreathHoldGate::request_reference);
  // switches to breath-hold gating. A reset() keeps the request.
  void request_breath_hold_reference(const BreathHoldBandBounds& bounds);
  [[nodiscard]] const BreathHoldGate& breath_hold() const { return breath_hold_; }
  // A new surrogate: the gate forgets everything and learns its cycles anew (reset()).
  bool set_surrogate(int region_index, GatingQuantity quantity);
  [[nodiscard]] State state() const { return state_; }
  // Why the periodicity filter last judged the breathing irregular (diagnostics).
  [[nodiscard]] IrregularCause irregular_cause() const { return periodicity_.last_irregular_cause(); }
  [[nodiscard]] const GateConfig& config() const { return config_; }

 private:
  bool in_window(double relative, double amplitude);
  void follow_baseline(bool completed, Regularity regularity);
  [[nodiscard]] double baseline() const;
  bool in_phase_window(double phase) const;
  void update_breath_hold(const GateInput& in, bool usable, GateOutput& out);

  GateConfig config_;
  CycleDetector cycles_;
  PeriodicityFilter periodicity_;
  BreathHoldGate breath_hold_;
  SignalPredictor predictor_;
  State state_ = State::kLearning;
  bool have_reference_ = false;
  double reference_baseline_ = 0.0;
  bool inside_ = false;  // hysteresis state of the window test
  // Ends of exhale of the cycles completed since the breathing was last irregular.
  std::array<double, CycleDetector::kRecentCycles> run_exhale_ends_{};
  std::size_t run_cycles_ = 0;
  bool requalifying_ = false;
};

}  // namespace respgate
