#include "core/gating/window_limits.hpp"

#include <cstdio>

namespace respgate {

namespace {

struct Set {
  double min, max, max_width;
  WindowLimit min_id, max_id, width_id;
};

Set limits_for(GatingQuantity quantity, WindowUnit unit, const WindowLimits& l) {
  if (unit == WindowUnit::kPercentOfAmplitude)
    return {l.min_percent,
            l.max_percent,
            l.max_width_percent,
            WindowLimit::kMinPercent,
            WindowLimit::kMaxPercent,
            WindowLimit::kMaxWidthPercent};
  if (quantity == GatingQuantity::kVolume)
    return {l.min_ml, l.max_ml, l.max_width_ml, WindowLimit::kMinMl, WindowLimit::kMaxMl, WindowLimit::kMaxWidthMl};
  return {l.min_mm, l.max_mm, l.max_width_mm, WindowLimit::kMinMm, WindowLimit::kMaxMm, WindowLimit::kMaxWidthMm};
}

}  // namespace

WindowLimit check_amplitude_window_limits(double lower, double upper, GatingQuantity quantity, WindowUnit unit,
                                          const WindowLimits& limits) {
  const Set s = limits_for(quantity, unit, limits);
  if (lower < s.min) return s.min_id;
  if (upper > s.max) return s.max_id;
  if (upper - lower > s.max_width) return s.width_id;
  return WindowLimit::kNone;
}

WindowLimit check_breath_hold_band_limits(double lower, double upper, GatingQuantity quantity,
                                          const WindowLimits& limits) {
  const bool ml = quantity == GatingQuantity::kVolume;
  const BreathHoldBandBounds b = breath_hold_band_bounds(quantity, limits);
  if (lower < b.min_lower) return ml ? WindowLimit::kBreathHoldMinMl : WindowLimit::kBreathHoldMinMm;
  if (upper > b.max_upper) return ml ? WindowLimit::kBreathHoldMaxMl : WindowLimit::kBreathHoldMaxMm;
  if (upper - lower > b.max_width) return ml ? WindowLimit::kBreathHoldMaxWidthMl : WindowLimit::kBreathHoldMaxWidthMm;
  return WindowLimit::kNone;
}

BreathHoldBandBounds breath_hold_band_bounds(GatingQuantity quantity, const WindowLimits& l) {
  if (quantity == GatingQuantity::kVolume)
    return {l.breath_hold_min_ml, l.breath_hold_max_ml, l.breath_hold_max_width_ml};
  return {l.breath_hold_min_mm, l.breath_hold_max_mm, l.breath_hold_max_width_mm};
}

double phase_window_width(double lower, double upper) { return lower <= upper ? upper - lower : 1.0 - lower + upper; }

WindowLimit check_phase_window_limits(double lower, double upper, const WindowLimits& limits) {
  return phase_window_width(lower, upper) > limits.phase_max_width ? WindowLimit::kPhaseMaxWidth : WindowLimit::kNone;
}

const char* window_limit_key(WindowLimit limit) {
  switch (limit) {
    case WindowLimit::kNone: return "";
    case WindowLimit::kMinMm: return "limits.window_min_mm";
    case WindowLimit::kMaxMm: return "limits.window_max_mm";
    case WindowLimit::kMaxWidthMm: return "limits.window_max_width_mm";
    case WindowLimit::kMinMl: return "limits.window_min_ml";
    case WindowLimit::kMaxMl: return "limits.window_max_ml";
    case WindowLimit::kMaxWidthMl: return "limits.window_max_width_ml";
    case WindowLimit::kMinPercent: return "limits.window_min_percent";
    case WindowLimit::kMaxPercent: return "limits.window_max_percent";
    case WindowLimit::kMaxWidthPercent: return "limits.window_max_width_percent";
    case WindowLimit::kPhaseMaxWidth: return "limits.phase_max_width";
    case WindowLimit::kBreathHoldMinMm: return "limits.breath_hold_min_mm";
    case WindowLimit::kBreathHoldMaxMm: return "limits.breath_hold_max_mm";
    case WindowLimit::kBreathHoldMaxWidthMm: return "limits.breath_hold_max_width_mm";
    case WindowLimit::kBreathHoldMinMl: return "limits.breath_hold_min_ml";
    case WindowLimit::kBreathHoldMaxMl: return "limits.breath_hold_max_ml";
    case WindowLimit::kBreathHoldMaxWidthMl: return "limits.breath_hold_max_width_ml";
  }
  return "";
}

double window_limit_value(WindowLimit limit, const WindowLimits& l) {
  switch (limit) {
    case WindowLimit::kNone: return 0.0;
    case WindowLimit::kMinMm: return l.min_mm;
    case WindowLimit::kMaxMm: return l.max_mm;
    case WindowLimit::kMaxWidthMm: return l.max_width_mm;
    case WindowLimit::kMinMl: return l.min_ml;
    case WindowLimit::kMaxMl: return l.max_ml;
    case WindowLimit::kMaxWidthMl: return l.max_width_ml;
    case WindowLimit::kMinPercent: return l.min_percent;
    case WindowLimit::kMaxPercent: return l.max_percent;
    case WindowLimit::kMaxWidthPercent: return l.max_width_percent;
    case WindowLimit::kPhaseMaxWidth: return l.phase_max_width;
    case WindowLimit::kBreathHoldMinMm: return l.breath_hold_min_mm;
    case WindowLimit::kBreathHoldMaxMm: return l.breath_hold_max_mm;
    case WindowLimit::kBreathHoldMaxWidthMm: return l.breath_hold_max_width_mm;
    case WindowLimit::kBreathHoldMinMl: return l.breath_hold_min_ml;
    case WindowLimit::kBreathHoldMaxMl: return l.breath_hold_max_ml;
    case WindowLimit::kBreathHoldMaxWidthMl: return l.breath_hold_max_width_ml;
  }
  return 0.0;
}

std::string describe_window_limit(WindowLimit limit, const WindowLimits& limits) {
  char value[32];
  std::snprintf(value, sizeof value, "%g", window_limit_value(limit, limits));
  const bool width = limit == WindowLimit::kMaxWidthMm || limit == WindowLimit::kMaxWidthMl ||
                     limit == WindowLimit::kMaxWidthPercent || limit == WindowLimit::kPhaseMaxWidth ||
                     limit == WindowLimit::kBreathHoldMaxWidthMm || limit == WindowLimit::kBreathHoldMaxWidthMl;
  const bool lower = limit == WindowLimit::kMinMm || limit == WindowLimit::kMinMl ||
                     limit == WindowLimit::kMinPercent || limit == WindowLimit::kBreathHoldMinMm ||
                     limit == WindowLimit::kBreathHoldMinMl;
  return std::string(width   ? "wider than"
                     : lower ? "below"
                             : "above") +
         " the clinical limit " + window_limit_key(limit) + " = " + value;
}

}  // namespace respgate
