// respgate-eval-gating: what the gate does on a regular simulated session, for amplitude and
// phase gating: duty cycle (beam-on share of the frames after the first beam-on) and the
// residual motion inside the gate (the phantom's true abdominal rise while the beam is on,
// beside the full breathing range).
//   respgate-eval-gating [--seconds S]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"

using namespace respgate;

namespace {

void run(const char* name, const PipelineConfig& config, double seconds) {
  PhantomConfig pc;
  pc.realtime_pacing = false;
  pc.abdomen_amplitude_mm = 10.0;
  pc.seed = 5;
  SimPhantom phantom(pc);
  Pipeline pipeline(phantom.intrinsics(), config);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult r;
  std::vector<double> on_rise, all_rise;
  bool started = false;
  int frames = 0;
  for (int k = 0; k < static_cast<int>(seconds * pc.frame_rate_hz); ++k) {
    if (phantom.read(frame, std::chrono::milliseconds(100)) != ReadStatus::kFrame) break;
    frame.capture_ns = static_cast<std::int64_t>(static_cast<double>(frame.seq) / pc.frame_rate_hz * 1e9);
    pipeline.process(frame, true, 0, r);
    started = started || r.beam_enable;
    if (!started) continue;
    ++frames;
    const double rise = frame.truth[1];  // abdomen.displacement_mm
    all_rise.push_back(rise);
    if (r.beam_enable) on_rise.push_back(rise);
  }
  if (on_rise.empty()) {
    std::printf("| %s | beam never on | | | |\n", name);
    return;
  }
  const auto [amin, amax] = std::minmax_element(all_rise.begin(), all_rise.end());
  const auto [omin, omax] = std::minmax_element(on_rise.begin(), on_rise.end());
  double mean = 0, sq = 0;
  for (double x : on_rise) mean += x;
  mean /= static_cast<double>(on_rise.size());
  for (double x : on_rise) sq += (x - mean) * (x - mean);
  std::printf("| %s | %.1f%% | %.2f .. %.2f mm (sd %.2f) | %.2f .. %.2f mm |\n", name,
              100.0 * static_cast<double>(on_rise.size()) / frames, *omin, *omax,
              std::sqrt(sq / static_cast<double>(on_rise.size())), *amin, *amax);
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 120.0;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
  std::printf(
      "respgate-eval-gating: %.0f s regular session, 15/min, abdomen 10 mm, 20 Hz, gate on the abdomen's "
      "displacement\n\n",
      seconds);
  std::printf("| gating | duty cycle | true abdominal rise while beam on | full range |\n|---|---|---|---|\n");
  PipelineConfig amplitude;  // default window: -1 .. +2.5 mm of the surrogate above end exhale
  run("amplitude, window -1 .. +2.5 mm", amplitude, seconds);
  PipelineConfig phase;
  phase.gate.mode = GateMode::kPhase;
  phase.gate.phase_lower = 0.35;
  phase.gate.phase_upper = 0.65;
  run("phase, window 35% .. 65%", phase, seconds);
  PipelineConfig predicted = amplitude;
  predicted.gate.prediction_horizon_s = 0.1;
  run("amplitude, 100 ms prediction", predicted, seconds);
  return 0;
}
