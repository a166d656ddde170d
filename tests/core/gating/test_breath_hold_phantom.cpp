// The whole pipeline on the phantom's breath-hold session (drivers/sim/breath_hold_session.hpp):
// free breathing, three 20 s holds at +10 mm, one that drifts down out of the band, one longer
// than the maximum hold time. Against the phantom's truth (the abdomen's mean rise, what its
// displacement measures): the beam is on only while the true level is inside the band, only
// after it has been stable there for the settling time, never beyond the maximum hold time; and
// it is on for most of what the truth allows. The truth is put in the surrogate's units by the
// least-squares gain of the measured displacement on it over the free breathing before the
// first hold (the surrogate rises more than the abdomen's mean surface). Prints the figures.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/breath_hold_session.hpp"
#include "drivers/sim/sim_phantom.hpp"

using namespace respgate;

namespace {

constexpr double kRateHz = 20.0;
// How far the measured level may lie from the truth's: surface noise of the region's mean and
// the error of the learned baseline (the truth's full exhale is 0).
constexpr double kToleranceMm = 0.5;

struct Frame_ {
  double truth_mm;  // in the surrogate's units once the gain is known
  double measured_mm;
  bool beam;
  HoldMask holds;
  BreathHoldState state;
  double hold_s;
};

// The frames the truth allows: inside the band, stable within the tolerance over the settling
// time, and within the maximum hold time since it entered the band.
std::vector<bool> truth_allows(const std::vector<Frame_>& f, const BreathHoldParams& p) {
  const int settle = static_cast<int>(std::lround(p.settling_s * kRateHz));
  std::vector<bool> out(f.size(), false);
  int entered = -1;
  for (std::size_t k = 0; k < f.size(); ++k) {
    const bool in = f[k].truth_mm >= p.lower && f[k].truth_mm <= p.upper;
    if (!in) {
      entered = -1;
      continue;
    }
    if (entered < 0) entered = static_cast<int>(k);
    const int i = static_cast<int>(k);
    if (i - entered < settle || (i - entered) / kRateHz > p.max_hold_s) continue;
    double lo = 1e9, hi = -1e9;
    for (int j = i - settle; j <= i; ++j) {
      lo = std::min(lo, f[static_cast<std::size_t>(j)].truth_mm);
      hi = std::max(hi, f[static_cast<std::size_t>(j)].truth_mm);
    }
    out[k] = hi - lo <= p.stability_tolerance;
  }
  return out;
}

// measured = gain * truth + offset over the frames before first_hold_s, by least squares.
double free_breathing_gain(const std::vector<Frame_>& f, double first_hold_s) {
  double n = 0, st = 0, sm = 0, stt = 0, stm = 0;
  for (std::size_t k = 0; k < f.size() && static_cast<double>(k) / kRateHz < first_hold_s; ++k) {
    if (!std::isfinite(f[k].measured_mm)) continue;
    n += 1, st += f[k].truth_mm, sm += f[k].measured_mm, stt += f[k].truth_mm * f[k].truth_mm,
        stm += f[k].truth_mm * f[k].measured_mm;
  }
  return (n * stm - st * sm) / (n * stt - st * st);
}

}  // namespace

TEST_CASE("breath-hold session on the phantom: beam on only inside the band after settling, as the truth allows") {
  const BreathHoldSession session;
  PhantomConfig pc;
  pc.realtime_pacing = false;
  pc.seed = 11;
  pc.waveform =
      std::make_shared<const BreathingWaveform>(breath_hold_phantom_waveform(session, pc.abdomen_amplitude_mm));
  const double mean_per_crest = abdomen_mean_rise_per_crest();
  SimPhantom phantom(pc);
  PipelineConfig config;
  config.gate.mode = GateMode::kBreathHold;
  const BreathHoldParams& bh = config.gate.breath_hold;
  Pipeline pipeline(phantom.intrinsics(), config);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult r;
  std::vector<Frame_> frames;
  const int n = static_cast<int>(breath_hold_session_duration_s(session) * kRateHz);
  for (int k = 0; k < n; ++k) {
    REQUIRE(phantom.read(frame, std::chrono::milliseconds(100)) == ReadStatus::kFrame);
    frame.capture_ns = static_cast<std::int64_t>(static_cast<double>(frame.seq) / kRateHz * 1e9);
    pipeline.process(frame, true, 0, r);
    REQUIRE(r.beam_enable == (r.hold_reasons == 0));
    const double measured_mm = r.region_count > 1 ? r.regions[1].displacement_mm : std::nan("");
    frames.push_back({frame.truth[1] * mean_per_crest, measured_mm, r.beam_enable, r.hold_reasons, r.breath_hold.state,
                      r.breath_hold.hold_s});
  }
  const double gain = free_breathing_gain(frames, hold_plateaus(session).front().start_s - session.ramp_s);
  for (Frame_& f : frames) f.truth_mm *= gain;
  INFO("gain of the surrogate on the abdomen's mean rise: " << gain);
  CHECK(std::abs(gain / kAbdomenSurrogatePerMeanRise - 1.0) < 0.05);
  const std::vector<bool> allowed = truth_allows(frames, bh);
  long on = 0, allowed_frames = 0, on_and_allowed = 0, false_enables = 0, on_while_truth_settling = 0;
  long on_before_baseline = 0, on_beyond_max = 0, exceeded_frames = 0;
  bool baseline_known = false;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Frame_& f = frames[k];
    baseline_known = baseline_known || (f.holds & kHoldNoBaseline) == 0;
    allowed_frames += allowed[k] ? 1 : 0;
    if ((f.holds & kHoldHoldTimeExceeded) != 0) ++exceeded_frames;
    if (!f.beam) continue;
    ++on;
    on_and_allowed += allowed[k] ? 1 : 0;
    if (f.truth_mm < bh.lower - kToleranceMm || f.truth_mm > bh.upper + kToleranceMm) ++false_enables;
    if (!baseline_known) ++on_before_baseline;
    if (f.hold_s > bh.max_hold_s) ++on_beyond_max;
    // Settling: the truth has been in the band (within the tolerance) for the settling time.
    const int settle = static_cast<int>(bh.settling_s * kRateHz);
    for (int j = std::max(0, static_cast<int>(k) - settle + 1); j <= static_cast<int>(k); ++j)
      if (frames[static_cast<std::size_t>(j)].truth_mm < bh.lower - kToleranceMm) {
        ++on_while_truth_settling;
        break;
      }
  }
  const std::uint32_t holds = r.breath_holds;
  const double duration_s = static_cast<double>(frames.size()) / kRateHz;
  std::printf(
      "breath-hold phantom session (%.0f s, %dx%d at 20 Hz, band [%g, %g] mm, settling %g s, max hold %g s; surrogate "
      "gain on the truth %.3f): "
      "%u holds counted (last %.2f s); beam on %.1f %% of frames, the truth allows %.1f %%; %.1f %% of the allowed "
      "frames on, %ld frames on that the truth does not allow; %ld false enables (true level outside the band by more "
      "than %.1f mm), %ld frames on beyond the "
      "maximum hold, %ld frames held for hold_time_exceeded\n",
      duration_s, pc.width, pc.height, bh.lower, bh.upper, bh.settling_s, bh.max_hold_s, gain, holds, r.last_hold_s,
      100.0 * static_cast<double>(on) / static_cast<double>(frames.size()),
      100.0 * static_cast<double>(allowed_frames) / static_cast<double>(frames.size()),
      allowed_frames > 0 ? 100.0 * static_cast<double>(on_and_allowed) / static_cast<double>(allowed_frames) : 0.0,
      on - on_and_allowed, false_enables, kToleranceMm, on_beyond_max, exceeded_frames);
  CHECK(false_enables == 0);
  CHECK(on_before_baseline == 0);
  CHECK(on_beyond_max == 0);
  CHECK(on_while_truth_settling == 0);
  CHECK(exceeded_frames > 0);  // the long hold reached the maximum
  CHECK(holds == 5);           // three regular, the drifting one (it settled before it drifted out), the long one
  // Availability: the beam is on for most frames the truth allows (the measured level settles
  // a little later than the truth, as it also carries noise).
  CHECK(static_cast<double>(on_and_allowed) >= 0.8 * static_cast<double>(allowed_frames));
}

TEST_CASE("breath-hold session waveform: plateaus at the level, free breathing between, deterministic") {
  const BreathHoldSession p;
  const BreathingWaveform w = breath_hold_session_waveform(p);
  const std::vector<HoldPlateau> plateaus = hold_plateaus(p);
  REQUIRE(plateaus.size() == 5);
  CHECK(w.at(plateaus[0].start_s + 10.0) == Approx(p.hold_level_mm));
  CHECK(w.at(plateaus[3].start_s + 10.0) == Approx(p.hold_level_mm + 10.0 * p.drift_mm_per_s));
  CHECK(plateaus[4].end_s - plateaus[4].start_s == Approx(p.long_hold_s));
  double free_max = 0.0;
  for (double t = 0.0; t < p.free_breathing_s; t += 0.01) free_max = std::max(free_max, w.at(t));
  CHECK(free_max == Approx(p.free_amplitude_mm).margin(0.01));
  CHECK(w.at(0.0) == Approx(0.0).margin(1e-9));  // starts at full exhale
  CHECK(breath_hold_session_waveform(p).rise == w.rise);
  BreathHoldSession bad;
  bad.hold_s = -1.0;
  CHECK_THROWS_WITH(breath_hold_session_waveform(bad), Catch::Contains("hold_s"));
}
