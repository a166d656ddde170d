#include "drivers/sim/breath_hold_session.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "drivers/sim/phantom_body.hpp"
#include "drivers/sim/sim_phantom.hpp"

namespace respgate {
namespace {

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("BreathHoldSession: ") + what);
}

void check(const BreathHoldSession& p) {
  require(p.free_breathing_s >= 0.0 && p.free_breathing_s <= 600.0, "free_breathing_s must be in 0 .. 600");
  require(p.free_amplitude_mm >= 0.0 && p.free_amplitude_mm <= 30.0, "free_amplitude_mm must be in 0 .. 30");
  require(p.rate_bpm >= 3.0 && p.rate_bpm <= 40.0, "rate_bpm must be in 3 .. 40");
  require(p.hold_level_mm > 0.0 && p.hold_level_mm <= 50.0, "hold_level_mm must be in (0, 50]");
  require(p.hold_s > 0.0 && p.hold_s <= 120.0, "hold_s must be in (0, 120]");
  require(p.regular_holds >= 0 && p.regular_holds <= 20, "regular_holds must be in 0 .. 20");
  require(p.breathing_between_s >= 0.0 && p.breathing_between_s <= 600.0, "breathing_between_s must be in 0 .. 600");
  require(std::abs(p.drift_mm_per_s) <= 5.0, "drift_mm_per_s must be within +-5");
  require(p.long_hold_s > 0.0 && p.long_hold_s <= 120.0, "long_hold_s must be in (0, 120]");
  require(p.ramp_s > 0.0 && p.ramp_s <= 10.0, "ramp_s must be in (0, 10]");
  require(p.sample_period_s >= 1e-3 && p.sample_period_s <= 0.1, "sample_period_s must be in 0.001 .. 0.1");
  require(p.hold_level_mm + p.drift_mm_per_s * p.hold_s >= 0.0, "the drifting hold would fall below full exhale");
}

// The session as segments, each a function of the time since its start.
enum class Segment { kBreathe, kRampUp, kHold, kRampDown };
struct Piece {
  Segment kind;
  double duration_s;
  double from_mm = 0.0;  // ramps and holds: level at the start
  double to_mm = 0.0;    // ramps: level at the end; holds: drift per second
};

std::vector<Piece> pieces(const BreathHoldSession& p) {
  const double period_s = 60.0 / p.rate_bpm;
  const auto whole_cycles = [&](double s) { return std::ceil(s / period_s - 1e-9) * period_s; };
  std::vector<Piece> out;
  out.push_back({Segment::kBreathe, whole_cycles(p.free_breathing_s)});
  const auto hold = [&](double duration_s, double drift) {
    const double end_mm = p.hold_level_mm + drift * duration_s;
    out.push_back({Segment::kRampUp, p.ramp_s, 0.0, p.hold_level_mm});
    out.push_back({Segment::kHold, duration_s, p.hold_level_mm, drift});
    out.push_back({Segment::kRampDown, p.ramp_s, end_mm, 0.0});
    out.push_back({Segment::kBreathe, whole_cycles(p.breathing_between_s)});
  };
  for (int i = 0; i < p.regular_holds; ++i) hold(p.hold_s, 0.0);
  hold(p.hold_s, p.drift_mm_per_s);
  hold(p.long_hold_s, 0.0);
  return out;
}

double level(const Piece& piece, double t_s, const BreathHoldSession& p) {
  switch (piece.kind) {
    case Segment::kBreathe: {
      const double c = std::cos(std::numbers::pi * (t_s * p.rate_bpm / 60.0 + 0.5));  // full exhale at t = 0
      return p.free_amplitude_mm * c * c * c * c;
    }
    case Segment::kRampUp:
    case Segment::kRampDown: {
      const double blend = 0.5 * (1.0 - std::cos(std::numbers::pi * t_s / piece.duration_s));
      return piece.from_mm + (piece.to_mm - piece.from_mm) * blend;
    }
    case Segment::kHold: return piece.from_mm + piece.to_mm * t_s;
  }
  return 0.0;
}

}  // namespace

double breath_hold_session_duration_s(const BreathHoldSession& params) {
  check(params);
  double total_s = 0.0;
  for (const Piece& piece : pieces(params)) total_s += piece.duration_s;
  return total_s;
}

std::vector<HoldPlateau> hold_plateaus(const BreathHoldSession& params) {
  check(params);
  std::vector<HoldPlateau> out;
  double start_s = 0.0;
  for (const Piece& piece : pieces(params)) {
    if (piece.kind == Segment::kHold) out.push_back({start_s, start_s + piece.duration_s, piece.to_mm});
    start_s += piece.duration_s;
  }
  return out;
}

BreathingWaveform breath_hold_session_waveform(const BreathHoldSession& params) {
  check(params);
  const std::vector<Piece> session = pieces(params);
  BreathingWaveform w;
  w.sample_period_s = params.sample_period_s;
  const double duration_s = breath_hold_session_duration_s(params);
  const auto n = static_cast<std::size_t>(std::floor(duration_s / params.sample_period_s + 1e-9)) + 1;
  w.rise.reserve(n);
  std::size_t piece = 0;
  double piece_start_s = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t_s = static_cast<double>(k) * params.sample_period_s;
    while (piece + 1 < session.size() && t_s >= piece_start_s + session[piece].duration_s) {
      piece_start_s += session[piece].duration_s;
      ++piece;
    }
    w.rise.push_back(std::max(0.0, level(session[piece], t_s - piece_start_s, params)));
  }
  return w;
}

double abdomen_mean_rise_per_crest() {
  const sim::PhantomBody body;
  const double length_mm = PhantomScene::torso_mid_x_mm - PhantomScene::torso_bottom_x_mm;
  const double area_mm2 = length_mm * 2.0 * PhantomScene::torso_half_width_mm;
  return (body.abdomen_volume_ml(1.0) - body.abdomen_volume_ml(0.0)) * 1000.0 / area_mm2;
}

BreathingWaveform breath_hold_phantom_waveform(const BreathHoldSession& params, double abdomen_amplitude_mm) {
  BreathingWaveform w = breath_hold_session_waveform(params);
  const double per_unit_mm = abdomen_amplitude_mm * abdomen_mean_rise_per_crest() * kAbdomenSurrogatePerMeanRise;
  for (double& rise : w.rise) rise = per_unit_mm > 0.0 ? rise / per_unit_mm : 0.0;
  return w;
}

}  // namespace respgate
