// respgate-eval: accuracy of the respiratory signals against the simulated phantom's ground
// truth, in the form of the dissertation's table (issue 3). For each simulated session it runs
// the same core::Pipeline as the daemon and prints, per region and signal, the Pearson
// correlation with the truth (gain and offset do not change it, so it is the correlation after
// gain/offset correction), and for a rigid object the RMS of each signal.
//   respgate-eval [--seconds S] [--noise-mm N] [--markdown]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/statistics.hpp"

using namespace respgate;

namespace {

struct Stats {
  double r[2][2] = {{0, 0}, {0, 0}};    // [region][0 displacement, 1 volume]: correlation
  double rms[2][2] = {{0, 0}, {0, 0}};  // RMS about the mean
};


double rms_about_mean(const std::vector<double>& a) {
  double m = 0;
  for (double x : a) m += x;
  m /= static_cast<double>(a.size());
  double s = 0;
  for (double x : a) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(a.size()));
}

// Unpaced frames carry the time they were rendered; time-based stages (breathing analysis,
// the gate) need the session's own clock.
std::int64_t session_ns(const Frame& f, const PhantomConfig& pc) {
  return static_cast<std::int64_t>(static_cast<double>(f.seq) / pc.frame_rate_hz * 1e9);
}

Stats run_session(PhantomConfig pc, double seconds) {
  pc.realtime_pacing = false;
  SimPhantom phantom(pc);
  Pipeline pipeline(phantom.intrinsics(), PipelineConfig{});
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult result;
  std::vector<double> truth[2][2], measured[2][2];
  const auto frames = static_cast<int>(seconds * pc.frame_rate_hz);
  for (int k = 0; k < frames; ++k) {
    if (phantom.read(frame, std::chrono::milliseconds(100)) != ReadStatus::kFrame) break;
    frame.capture_ns = session_ns(frame, pc);  // unpaced: give the pipeline session time
    pipeline.process(frame, true, 0, result);
    if (result.region_count < 2) continue;
    for (std::size_t r = 0; r < 2; ++r) {
      const RegionSignal& s = result.regions[r];
      if (!std::isfinite(s.displacement_mm)) continue;
      truth[r][0].push_back(frame.truth[r]);          // thorax/abdomen displacement
      truth[r][1].push_back(frame.truth[2 + r]);      // thorax/abdomen volume
      measured[r][0].push_back(s.displacement_mm);
      measured[r][1].push_back(s.volume_ml);
    }
  }
  Stats st;
  for (int r = 0; r < 2; ++r)
    for (int q = 0; q < 2; ++q) {
      st.r[r][q] = test::pearson(truth[r][q], measured[r][q]);
      st.rms[r][q] = rms_about_mean(measured[r][q]);
    }
  return st;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0, noise_mm = 10.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--noise-mm") && i + 1 < argc) noise_mm = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: respgate-eval [--seconds S] [--noise-mm N]\n");
      return 2;
    }
  }
  PhantomConfig base;
  base.noise_mm_at_ref = noise_mm;
  std::printf("respgate-eval: %.0f s sessions at 20 Hz, 200x200, depth noise %.1f mm on the couch under the camera\n\n",
              seconds, noise_mm);
  std::printf("| session | published | thorax distance | thorax volume | abdomen distance | abdomen volume |\n");
  std::printf("|---|---|---|---|---|---|\n");
  const auto row = [&](const char* name, const char* published, const Stats& s) {
    std::printf("| %s | %s | %.3f | %.3f | %.3f | %.3f |\n", name, published, s.r[0][0], s.r[0][1], s.r[1][0], s.r[1][1]);
    std::fflush(stdout);
  };
  for (const double a : {1.5, 3.0, 5.0, 10.0, 18.0}) {
    PhantomConfig pc = base;
    pc.rate_bpm = 12.0;
    pc.thorax_amplitude_mm = pc.abdomen_amplitude_mm = a;
    char name[64];
    std::snprintf(name, sizeof name, "amplitude %.1f mm, 12/min", a);
    row(name, a <= 1.5 ? "0.65" : (a > 5.0 ? "> 0.8" : "-"), run_session(pc, seconds));
  }
  for (const double bpm : {3.0, 6.0, 12.0, 18.0, 25.0}) {
    PhantomConfig pc = base;
    pc.rate_bpm = bpm;
    pc.thorax_amplitude_mm = pc.abdomen_amplitude_mm = 10.0;
    char name[64];
    std::snprintf(name, sizeof name, "rate %.0f/min, 10 mm", bpm);
    // At 3/min a 60 s session holds three breaths: use at least four.
    row(name, "> 0.8", run_session(pc, std::max(seconds, 4.0 * 60.0 / bpm)));
  }
  {
    // Chest breathing that turns abdominal half-way; the breathing type after a 20 s warm-up.
    PhantomConfig pc = base;
    pc.realtime_pacing = false;
    pc.rate_bpm = 15.0;
    pc.thorax_amplitude_mm = 10.0;
    pc.abdomen_amplitude_mm = 3.0;
    const double session_s = std::max(2.0 * seconds, 80.0);
    pc.switch_breathing_after_s = session_s / 2.0;
    SimPhantom phantom(pc);
    Pipeline pipeline(phantom.intrinsics(), PipelineConfig{});
    Frame frame;
    frame.resize(pc.width, pc.height);
    FrameResult result;
    int judged = 0, correct = 0, unknown = 0;
    for (int k = 0; k < static_cast<int>(session_s * pc.frame_rate_hz); ++k) {
      if (phantom.read(frame, std::chrono::milliseconds(100)) != ReadStatus::kFrame) break;
      frame.capture_ns = session_ns(frame, pc);
      pipeline.process(frame, true, 0, result);
      const double t_s = static_cast<double>(frame.seq) / pc.frame_rate_hz;
      if (t_s < 20.0) continue;
      const BreathingType truth = t_s < pc.switch_breathing_after_s ? BreathingType::kChest : BreathingType::kAbdominal;
      ++judged;
      correct += result.breathing.type == truth ? 1 : 0;
      unknown += result.breathing.type == BreathingType::kUnknown ? 1 : 0;
    }
    std::printf("\nBreathing type, %.0f s session switching from chest (10 mm vs 3 mm) to abdominal at %.0f s, after a 20 s "
                "warm-up: %.1f%% of %d frames correct (%d unknown)\n",
                session_s, pc.switch_breathing_after_s, 100.0 * correct / std::max(judged, 1), judged, unknown);
  }
  PhantomConfig rigid = base;
  rigid.thorax_amplitude_mm = rigid.abdomen_amplitude_mm = 0.0;
  const Stats s = run_session(rigid, seconds);
  std::printf("\nRigid object (no breathing), RMS of each signal (published: ~0.1 mm):\n");
  std::printf("| signal | thorax | abdomen |\n|---|---|---|\n");
  std::printf("| distance (mm) | %.3f | %.3f |\n| volume (ml) | %.2f | %.2f |\n", s.rms[0][0], s.rms[1][0], s.rms[0][1],
              s.rms[1][1]);
  return 0;
}
