#pragma once
// Breath-hold gating (deep-inspiration breath hold, DIBH): the beam may be on while the
// surrogate holds within a target band above the free-breathing end-exhale baseline, after it
// has been stable there for a settling time, for at most a maximum hold time.
//
// Per usable sample, with the level relative to the baseline (surrogate units):
//   no_baseline     the gate has not learned the free-breathing baseline yet: hold;
//   free_breathing  the level is below the band: hold (out_of_window);
//   above_band      the level is above the band: hold (out_of_window);
//   settling        inside the band, but not yet stable for settling_s: hold (settling);
//                   stable means the spread (max - min) of the level since the settling began
//                   stays within the stability tolerance; a larger spread starts it again;
//   in_window       settled: the beam may be on (when armed and nothing upstream holds); it
//                   stays so until the level leaves the band, which holds in the same frame;
//   hold_exceeded   the level has been in the band for longer than max_hold_s: hold
//                   (hold_time_exceeded) until it has left the band (the patient breathed
//                   out); only then can a new hold start.
// A hold starts when the level enters the band and ends when a usable level leaves it; its
// time is measured from its start, so the maximum bounds the patient's breath hold, not the
// beam-on time. A sample without a usable level (no fresh frame, too few points) does not end
// the hold, and its timer runs on; but the stability was not seen, so the hold settles again.
// A hold is counted once it has settled (reached in_window): holds() and the durations of the
// last and of all counted holds.
// Reference hold (request_reference): the next stable hold (or the current one), a level
// stable within the tolerance for settling_s whatever the band, sets the target: the band
// becomes its mean +- the half-width, if that band lies within the given limits (otherwise the
// request waits for a hold that does). Until then the gate holds (taking_reference).
// Pure computation, fixed size, allocation-free.
#include <cstdint>

#include "core/gating/hold_reasons.hpp"

namespace respgate {

struct BreathHoldParams {
  double lower = 8.0;  // band relative to the end-exhale baseline, surrogate units
  double upper = 12.0;
  double settling_s = 2.0;
  double stability_tolerance = 1.0;  // spread of the level while settling, surrogate units
  double max_hold_s = 25.0;
  double reference_half_width = 2.0;  // band = reference level +- this

  bool operator==(const BreathHoldParams&) const = default;
};

enum class BreathHoldState : std::uint8_t {
  kNoBaseline,
  kFreeBreathing,
  kAboveBand,
  kSettling,
  kInWindow,
  kHoldExceeded,
};

// "no_baseline", "free_breathing", "above_band", "settling", "in_window", "hold_exceeded".
const char* breath_hold_state_name(BreathHoldState state);

struct BreathHoldOutput {
  BreathHoldState state = BreathHoldState::kNoBaseline;
  HoldMask hold_reasons = 0;  // the breath-hold gate's own reasons
  bool holding = false;       // a hold is in progress (the level entered the band and has not left it)
  double hold_s = 0.0;        // time since the hold started; 0 when none
  double time_left_s = 0.0;   // max_hold_s - hold_s, at least 0; 0 when no hold
  bool settled_now = false;   // this sample completed the settling
  bool reference_pending = false;
};

// The clinical bounds a reference band must lie in (the limits of the band commands).
struct BreathHoldBandBounds {
  double min_lower = 0.0, max_upper = 0.0, max_width = 0.0;
};

class BreathHoldGate {
 public:
  explicit BreathHoldGate(const BreathHoldParams& params) : params_(params) {}

  // A usable sample: level relative to the baseline; baseline_known false holds (no_baseline).
  BreathHoldOutput update(std::int64_t t_ns, double level, bool baseline_known);
  // A sample without a usable level: holds, and the hold must settle again.
  BreathHoldOutput unusable(std::int64_t t_ns, bool baseline_known);
  // After a stall: the hold in progress must settle again on fresh samples.
  void resettle();
  // Band relative to the baseline: finite, lower < upper. False changes nothing.
  bool set_band(double lower, double upper);
  void request_reference(const BreathHoldBandBounds& bounds);
  // Forget holds in progress and counts; keep the parameters and a pending reference.
  void reset();

  [[nodiscard]] const BreathHoldParams& params() const { return params_; }
  [[nodiscard]] bool reference_pending() const { return reference_pending_; }
  [[nodiscard]] std::uint32_t holds() const { return holds_; }
  [[nodiscard]] double last_hold_s() const { return last_hold_s_; }
  [[nodiscard]] double total_hold_s() const { return total_hold_s_; }

 private:
  struct Run {  // the level's stability since start_ns
    std::int64_t start_ns = 0;
    double min = 0.0, max = 0.0, sum = 0.0;
    std::uint32_t count = 0;
  };
  void track_stability(std::int64_t t_ns, double level);
  void maybe_adopt_reference(std::int64_t t_ns);
  void enter_band(std::int64_t t_ns);
  void leave_band(std::int64_t t_ns);
  [[nodiscard]] BreathHoldState in_band_state(std::int64_t t_ns, bool& settled_now);
  [[nodiscard]] BreathHoldOutput output(std::int64_t t_ns, BreathHoldState state) const;

  BreathHoldParams params_;
  Run run_;
  bool holding_ = false;
  std::int64_t hold_start_ns_ = 0;
  std::int64_t settle_from_ns_ = 0;  // settling counts from here (band entry, instability, resettle)
  bool settled_ = false;             // this hold has reached in_window
  bool exceeded_ = false;
  bool counted_ = false;
  bool reference_pending_ = false;
  BreathHoldBandBounds reference_bounds_;
  std::uint32_t holds_ = 0;
  double last_hold_s_ = 0.0;
  double total_hold_s_ = 0.0;
};

}  // namespace respgate
