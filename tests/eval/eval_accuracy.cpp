// respgate-eval: accuracy of the respiratory signals against the simulated phantom's ground
// truth, in the form of the dissertation's table. For each simulated session it runs
// the same core::Pipeline as the daemon and prints, per region and signal, the Pearson
// correlation with the truth (gain and offset do not change it, so it is the correlation after
// gain/offset correction), and for a rigid object the RMS of each signal.
//   respgate-eval [--seconds S] [--noise-mm N] [--only TEXT] [--no-smoothing]
// --only runs the sessions whose name contains TEXT ("amplitude", "rate", "type", "rigid",
// "lag"); --no-smoothing sets SignalParams::smoothing_max_lag_frames = 0 (for comparison).
// A signal's unknown samples (NaN: the first frames, while the per-pixel model learns) are left
// out of its figures; the counts are printed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/statistics.hpp"

using namespace respgate;

namespace {

PipelineConfig g_config;  // the pipeline's defaults, unless --no-smoothing

struct Series {
  std::vector<double> truth, measured;  // paired, finite samples only
  int unknown = 0;                      // samples left out (NaN)
  void add(double t, double m) {
    if (!std::isfinite(m)) {
      ++unknown;
      return;
    }
    truth.push_back(t);
    measured.push_back(m);
  }
};

struct Stats {
  double r[2][2] = {{0, 0}, {0, 0}};    // [region][0 displacement, 1 volume]: correlation
  double rms[2][2] = {{0, 0}, {0, 0}};  // RMS about the mean
  double lag_ms[2] = {0, 0};            // displacement behind the truth (cross-correlation peak)
  int unknown[2][2] = {{0, 0}, {0, 0}};
};

double rms_about_mean(const std::vector<double>& a) {
  if (a.empty()) return std::nan("");
  double m = 0;
  for (double x : a) m += x;
  m /= static_cast<double>(a.size());
  double s = 0;
  for (double x : a) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(a.size()));
}

// Delay (in samples, sub-sample by a parabola through the peak) that maximises the correlation
// of measured[k] with truth[k - delay]; positive: the measurement lags.
double lag_samples(const std::vector<double>& truth, const std::vector<double>& measured) {
  constexpr int kMax = 6;
  const auto n = static_cast<int>(truth.size());
  if (n < 4 * kMax) return std::nan("");
  double c[2 * kMax + 1];
  for (int d = -kMax; d <= kMax; ++d) {
    std::vector<double> a, b;
    for (int k = kMax; k < n - kMax; ++k) {
      a.push_back(truth[static_cast<std::size_t>(k - d)]);
      b.push_back(measured[static_cast<std::size_t>(k)]);
    }
    c[d + kMax] = test::pearson(a, b);
  }
  int best = 0;
  for (int i = 1; i <= 2 * kMax; ++i)
    if (c[i] > c[best]) best = i;
  if (best == 0 || best == 2 * kMax) return best - kMax;
  const double y0 = c[best - 1], y1 = c[best], y2 = c[best + 1];
  const double den = y0 - 2.0 * y1 + y2;
  return best - kMax + (den < 0.0 ? 0.5 * (y0 - y2) / den : 0.0);
}

// Unpaced frames carry the time they were rendered; time-based stages (breathing analysis,
// the gate) need the session's own clock.
std::int64_t session_ns(const Frame& f, const PhantomConfig& pc) {
  return static_cast<std::int64_t>(static_cast<double>(f.seq) / pc.frame_rate_hz * 1e9);
}

Stats run_session(PhantomConfig pc, double seconds) {
  pc.realtime_pacing = false;
  SimPhantom phantom(pc);
  Pipeline pipeline(phantom.intrinsics(), g_config);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult result;
  Series series[2][2];
  // For the lag: every frame of the session, the truth and the displacement (held over a NaN).
  std::vector<double> lag_truth[2], lag_measured[2];
  const auto frames = static_cast<int>(seconds * pc.frame_rate_hz);
  for (int k = 0; k < frames; ++k) {
    if (phantom.read(frame, std::chrono::milliseconds(100)) != ReadStatus::kFrame) break;
    frame.capture_ns = session_ns(frame, pc);  // unpaced: give the pipeline session time
    pipeline.process(frame, true, 0, result);
    if (result.region_count < 2) continue;
    for (std::size_t r = 0; r < 2; ++r) {
      const RegionSignal& s = result.regions[r];
      series[r][0].add(frame.truth[r], s.displacement_mm);  // thorax/abdomen displacement
      series[r][1].add(frame.truth[2 + r], s.volume_ml);    // thorax/abdomen volume
      if (std::isfinite(s.displacement_mm)) {
        lag_truth[r].push_back(frame.truth[r]);
        lag_measured[r].push_back(s.displacement_mm);
      }
    }
  }
  Stats st;
  for (std::size_t r = 0; r < 2; ++r) {
    for (std::size_t q = 0; q < 2; ++q) {
      st.r[r][q] = test::pearson(series[r][q].truth, series[r][q].measured);
      st.rms[r][q] = rms_about_mean(series[r][q].measured);
      st.unknown[r][q] = series[r][q].unknown;
    }
    st.lag_ms[r] = 1000.0 * lag_samples(lag_truth[r], lag_measured[r]) / pc.frame_rate_hz;
  }
  return st;
}

// Share of frames after the warm-up whose breathing type is the expected one (switch_s < 0:
// no switch).
struct TypeStats {
  int judged = 0, correct = 0, unknown = 0;
};
TypeStats run_type_session(PhantomConfig pc, double session_s, double warmup_s, BreathingType before,
                           BreathingType after) {
  pc.realtime_pacing = false;
  SimPhantom phantom(pc);
  Pipeline pipeline(phantom.intrinsics(), g_config);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult result;
  TypeStats ts;
  for (int k = 0; k < static_cast<int>(session_s * pc.frame_rate_hz); ++k) {
    if (phantom.read(frame, std::chrono::milliseconds(100)) != ReadStatus::kFrame) break;
    frame.capture_ns = session_ns(frame, pc);
    pipeline.process(frame, true, 0, result);
    const double t_s = static_cast<double>(frame.seq) / pc.frame_rate_hz;
    if (t_s < warmup_s) continue;
    const bool switched = pc.switch_breathing_after_s >= 0.0 && t_s >= pc.switch_breathing_after_s;
    ++ts.judged;
    ts.correct += result.breathing.type == (switched ? after : before) ? 1 : 0;
    ts.unknown += result.breathing.type == BreathingType::kUnknown ? 1 : 0;
  }
  return ts;
}

bool wanted(const std::string& only, const char* name) { return std::string(name).find(only) != std::string::npos; }

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0, noise_mm = 10.0;
  std::string only;  // run only the sessions whose name contains this
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--noise-mm") && i + 1 < argc)
      noise_mm = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc)
      only = argv[++i];
    else if (!std::strcmp(argv[i], "--no-smoothing"))
      g_config.signals.smoothing_max_lag_frames = 0.0;
    else {
      std::fprintf(stderr, "usage: respgate-eval [--seconds S] [--noise-mm N] [--only TEXT] [--no-smoothing]\n");
      return 2;
    }
  }
  PhantomConfig base;
  base.noise_mm_at_ref = noise_mm;
  std::printf(
      "respgate-eval: %.0f s sessions at 20 Hz, 200x200, depth noise %.1f mm on the couch under the camera; "
      "signal smoothing: at most %.1f frames of lag\n\n",
      seconds, noise_mm, g_config.signals.smoothing_max_lag_frames);
  std::printf("| session | published | thorax distance | thorax volume | abdomen distance | abdomen volume |\n");
  std::printf("|---|---|---|---|---|---|\n");
  int unknown_displacement = 0, unknown_volume = 0, sessions = 0;
  const auto row = [&](const char* name, const char* published, const Stats& s) {
    std::printf("| %s | %s | %.3f | %.3f | %.3f | %.3f |\n", name, published, s.r[0][0], s.r[0][1], s.r[1][0],
                s.r[1][1]);
    std::fflush(stdout);
    unknown_displacement = std::max(unknown_displacement, std::max(s.unknown[0][0], s.unknown[1][0]));
    unknown_volume = std::max(unknown_volume, std::max(s.unknown[0][1], s.unknown[1][1]));
    ++sessions;
  };
  for (const double a : {1.5, 3.0, 5.0, 10.0, 18.0}) {
    PhantomConfig pc = base;
    pc.rate_bpm = 12.0;
    pc.thorax_amplitude_mm = pc.abdomen_amplitude_mm = a;
    char name[64];
    std::snprintf(name, sizeof name, "amplitude %.1f mm, 12/min", a);
    if (!wanted(only, name)) continue;
    row(name, a <= 1.5 ? "0.65" : (a > 5.0 ? "> 0.8" : "-"), run_session(pc, seconds));
  }
  for (const double bpm : {3.0, 6.0, 12.0, 18.0, 25.0}) {
    PhantomConfig pc = base;
    pc.rate_bpm = bpm;
    pc.thorax_amplitude_mm = pc.abdomen_amplitude_mm = 10.0;
    char name[64];
    std::snprintf(name, sizeof name, "rate %.0f/min, 10 mm", bpm);
    if (!wanted(only, name)) continue;
    // At 3/min a 60 s session holds three breaths: use at least four.
    row(name, "> 0.8", run_session(pc, std::max(seconds, 4.0 * 60.0 / bpm)));
  }
  if (sessions > 0)
    std::printf(
        "\nUnknown samples left out (the first frames of a session): at most %d of the displacement, %d of the "
        "volume, per region and session\n",
        unknown_displacement, unknown_volume);

  if (wanted(only, "lag")) {
    // How far the displacement lags the truth: the delay of the best cross-correlation. The
    // signal smoothing's lag shrinks as the breathing grows against the noise.
    std::printf("\nLag of the distance signal behind the truth (ms; cross-correlation peak, 1 frame = 50 ms):\n");
    std::printf("| session | thorax | abdomen |\n|---|---|---|\n");
    const double cases[][2] = {{1.5, 12.0}, {5.0, 12.0}, {10.0, 12.0}, {10.0, 25.0}, {18.0, 25.0}};
    for (const auto& c : cases) {
      PhantomConfig pc = base;
      pc.thorax_amplitude_mm = pc.abdomen_amplitude_mm = c[0];
      pc.rate_bpm = c[1];
      const Stats s = run_session(pc, seconds);
      std::printf("| %.1f mm, %.0f/min | %.0f | %.0f |\n", c[0], c[1], s.lag_ms[0], s.lag_ms[1]);
      std::fflush(stdout);
    }
  }

  if (wanted(only, "breathing type")) {
    // Chest breathing that turns abdominal half-way; the breathing type after a 20 s warm-up.
    PhantomConfig pc = base;
    pc.rate_bpm = 15.0;
    pc.thorax_amplitude_mm = 10.0;
    pc.abdomen_amplitude_mm = 3.0;
    const double session_s = std::max(2.0 * seconds, 80.0);
    pc.switch_breathing_after_s = session_s / 2.0;
    const TypeStats ts = run_type_session(pc, session_s, 20.0, BreathingType::kChest, BreathingType::kAbdominal);
    std::printf(
        "\nBreathing type, %.0f s session switching from chest (10 mm vs 3 mm) to abdominal at %.0f s, after a 20 s "
        "warm-up: %.1f%% of %d frames correct (%d unknown); energy window T = %.0f s\n",
        session_s, pc.switch_breathing_after_s, 100.0 * ts.correct / std::max(ts.judged, 1), ts.judged, ts.unknown,
        g_config.analysis.energy_window_s);
    // Steady chest or abdominal breathing at the ends of the rate range (long pauses at 3/min).
    std::printf("Steady breathing, %.0f s after a 20 s warm-up, share of frames correct:\n", seconds);
    std::printf("| rate | chest (10 vs 3 mm) | abdominal (3 vs 10 mm) |\n|---|---|---|\n");
    for (const double bpm : {3.0, 12.0, 25.0}) {
      PhantomConfig steady = base;
      steady.rate_bpm = bpm;
      double share[2];
      for (int k = 0; k < 2; ++k) {
        steady.thorax_amplitude_mm = k == 0 ? 10.0 : 3.0;
        steady.abdomen_amplitude_mm = k == 0 ? 3.0 : 10.0;
        const BreathingType expected = k == 0 ? BreathingType::kChest : BreathingType::kAbdominal;
        const TypeStats s = run_type_session(steady, 20.0 + seconds, 20.0, expected, expected);
        share[k] = 100.0 * s.correct / std::max(s.judged, 1);
      }
      std::printf("| %.0f/min | %.1f%% | %.1f%% |\n", bpm, share[0], share[1]);
      std::fflush(stdout);
    }
  }

  if (!wanted(only, "rigid")) return 0;
  PhantomConfig rigid = base;
  rigid.thorax_amplitude_mm = rigid.abdomen_amplitude_mm = 0.0;
  const Stats s = run_session(rigid, seconds);
  std::printf("\nRigid object (no breathing), RMS of each signal (published: ~0.1 mm):\n");
  std::printf("| signal | thorax | abdomen |\n|---|---|---|\n");
  std::printf("| distance (mm) | %.3f | %.3f |\n| volume (ml) | %.2f | %.2f |\n", s.rms[0][0], s.rms[1][0], s.rms[0][1],
              s.rms[1][1]);
  return 0;
}
