// Benchmark: the couch re-check (core/scene/couch_monitor.hpp) on every n-th frame of the phantom,
// against the couch the pipeline found at session start, on the frame the daemon hands it
// (the pipeline's filtered frame) and, for comparison, on the raw frame. Prints per size and
// frame kind how many re-checks found no couch or a moved couch, and the largest shift and
// tilt seen. Deterministic (the phantom's frames depend on their seq only); not a test.
//   bench_couch_recheck [frames] [every_nth] [abdomen_amplitude_mm]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/pipeline/pipeline.hpp"
#include "core/scene/couch_monitor.hpp"
#include "drivers/sim/sim_phantom.hpp"

using namespace respgate;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(10, std::atoi(argv[1])) : 1200;
  const auto every = static_cast<std::uint64_t>(argc > 2 ? std::max(1, std::atoi(argv[2])) : 10);
  const double abdomen_mm = argc > 3 ? std::atof(argv[3]) : PhantomConfig{}.abdomen_amplitude_mm;
  std::printf("%-8s %-9s %7s %10s %6s %13s %14s\n", "size", "frame", "checks", "not_found", "moved", "max_shift_mm",
              "max_tilt_deg");
  for (const int size : {160, 200}) {
    for (const bool filtered : {true, false}) {
      PhantomConfig pc;
      pc.width = pc.height = size;
      pc.realtime_pacing = false;
      pc.abdomen_amplitude_mm = abdomen_mm;
      pc.thorax_amplitude_mm = abdomen_mm / 2.0;
      SimPhantom phantom(pc);
      Pipeline pipeline(phantom.intrinsics(), PipelineConfig{});
      CouchMonitor monitor(phantom.intrinsics());
      Frame frame;
      frame.resize(size, size);
      FrameResult result;
      int checks = 0, not_found = 0, moved = 0;
      double max_shift_mm = 0.0, max_tilt_deg = 0.0;
      for (int i = 0; i < frames; ++i) {
        if (phantom.read(frame, std::chrono::milliseconds(100)) != ReadStatus::kFrame) return 1;
        pipeline.process(frame, true, 0, result);
        if (!pipeline.geometry() || frame.seq % every != 0) continue;
        const CouchCheck c = monitor.check(filtered ? pipeline.filtered_frame() : frame, pipeline.geometry()->couch);
        ++checks;
        not_found += c.found ? 0 : 1;
        moved += c.found && c.moved ? 1 : 0;
        if (!c.found) continue;
        max_shift_mm = std::max(max_shift_mm, std::abs(c.shift_mm));
        max_tilt_deg = std::max(max_tilt_deg, c.tilt_deg);
      }
      std::printf("%3dx%-4d %-9s %7d %10d %6d %13.2f %14.3f\n", size, size, filtered ? "filtered" : "raw", checks,
                  not_found, moved, max_shift_mm, max_tilt_deg);
    }
  }
  return 0;
}
