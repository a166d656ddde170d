#pragma once
// Clinical limits on the gate's windows: the widest and the farthest windows a daemon accepts,
// from its configuration or from an operator's command. A window outside them is refused, and
// the refusal names the limit (the configuration key that sets it), so a typo such as
// `set-window -1000 1000` can never become "gate on anything".
//
// Defaults (conservative: free-breathing gating on a surface surrogate; a site that gates in
// deep-inspiration breath hold, or on larger regions, widens them in its configuration):
// - displacement (mm, relative to the end-exhale baseline): edges within -5 .. +10 mm, at most
//   6 mm wide. A surface window of 3-5 mm is usual; the tumour can move 1-2x the surface, so a
//   wider one no longer limits its residual motion to the few mm that gating is for.
// - volume (ml): edges within -300 .. +600 ml, at most 400 ml wide (a 20 x 30 cm region moves
//   about 60 ml per mm, so these are the displacement limits in ml).
// - percent of the recent amplitude (gate.window_unit = "percent"): edges within -20 .. 100 %,
//   at most 50 % wide (0 % is end of exhale, 100 % end of inhale).
// - phase windows: at most 0.5 of the cycle wide (a window across end of inhale counts its
//   width through 1 -> 0).
// - breath-hold bands (gate.mode = "breath_hold", relative to the free-breathing end-exhale
//   baseline), chosen: displacement +3 .. +30 mm, at most 8 mm wide; volume +180 .. +1800 ml,
//   at most 480 ml wide (the displacement limits at 60 ml per mm, as above). A band lower than
//   +3 mm lies within ordinary free breathing, so it would not demand a deep-inspiration hold;
//   a deep inspiration lifts the chest surface by one to a few centimetres; a band much wider
//   than the usual few mm either side of the target no longer keeps the hold reproducible.
#include <string>

#include "core/gating/breath_hold.hpp"
#include "core/gating/gate.hpp"

namespace respgate {

struct WindowLimits {
  double min_mm = -5.0, max_mm = 10.0, max_width_mm = 6.0;
  double min_ml = -300.0, max_ml = 600.0, max_width_ml = 400.0;
  double min_percent = -20.0, max_percent = 100.0, max_width_percent = 50.0;
  double phase_max_width = 0.5;
  double breath_hold_min_mm = 3.0, breath_hold_max_mm = 30.0, breath_hold_max_width_mm = 8.0;
  double breath_hold_min_ml = 180.0, breath_hold_max_ml = 1800.0, breath_hold_max_width_ml = 480.0;

  bool operator==(const WindowLimits&) const = default;
};

// Which limit a window breaks (kNone: within every limit).
enum class WindowLimit : unsigned char {
  kNone,
  kMinMm,
  kMaxMm,
  kMaxWidthMm,
  kMinMl,
  kMaxMl,
  kMaxWidthMl,
  kMinPercent,
  kMaxPercent,
  kMaxWidthPercent,
  kPhaseMaxWidth,
  kBreathHoldMinMm,
  kBreathHoldMaxMm,
  kBreathHoldMaxWidthMm,
  kBreathHoldMinMl,
  kBreathHoldMaxMl,
  kBreathHoldMaxWidthMl,
};

// The amplitude window [lower, upper] for a surrogate of this quantity in this unit. Assumes
// finite edges with lower < upper (checked before). No allocation.
WindowLimit check_amplitude_window_limits(double lower, double upper, GatingQuantity quantity, WindowUnit unit,
                                          const WindowLimits& limits);
// The phase window (both edges in 0..1, lower != upper; lower > upper: across end of inhale).
WindowLimit check_phase_window_limits(double lower, double upper, const WindowLimits& limits);
// A breath-hold band (finite, lower < upper, checked before) for a surrogate of this quantity.
WindowLimit check_breath_hold_band_limits(double lower, double upper, GatingQuantity quantity,
                                          const WindowLimits& limits);
// The same limits as bounds for a band a reference hold sets (BreathHoldGate::request_reference).
BreathHoldBandBounds breath_hold_band_bounds(GatingQuantity quantity, const WindowLimits& limits);
// Width of a phase window, through 1 -> 0 when lower > upper.
double phase_window_width(double lower, double upper);

// The configuration key of a limit ("limits.window_max_width_mm") and its value.
const char* window_limit_key(WindowLimit limit);
double window_limit_value(WindowLimit limit, const WindowLimits& limits);
// "outside the clinical limit limits.window_max_width_mm = 6": short enough for a CommandAck
// reason together with the window itself.
std::string describe_window_limit(WindowLimit limit, const WindowLimits& limits);

}  // namespace respgate
