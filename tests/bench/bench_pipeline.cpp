// Benchmark: per-frame processing time of the pipeline (points, signals, gate) on frames of
// the simulated phantom, at several resolutions. Prints median and 99th percentile and the
// share of the 20 Hz frame period; also the correlation of each region's signals with the
// phantom's ground truth, as a sanity check. Not a test: timings on a shared VM are noisy.
//   bench_pipeline [frames_per_resolution] [binning: auto (default), 1, 2, 3 or 4]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/statistics.hpp"

using namespace respgate;

namespace {}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 400;
  PipelineConfig config;
  if (argc > 2 && std::string(argv[2]) != "auto") config.filters.binning.factor = std::atoi(argv[2]);
  if (const std::string why = config.filters.check(); !why.empty()) {
    std::fprintf(stderr, "bench_pipeline: %s\n", why.c_str());
    return 2;
  }
  const int sizes[][2] = {{176, 144}, {200, 200}, {320, 240}, {512, 424}, {640, 480}};
  std::printf("%-9s %8s %10s %10s %10s %12s %8s %8s %8s %8s\n", "size", "frames", "median_us", "p99_us", "max_us",
              "share_20Hz", "r_th_d", "r_ab_d", "r_th_v", "r_ab_v");
  for (const auto& s : sizes) {
    PhantomConfig pc;
    pc.width = s[0];
    pc.height = s[1];
    pc.realtime_pacing = false;
    SimPhantom phantom(pc);
    std::vector<Frame> input(static_cast<std::size_t>(frames));
    for (auto& f : input) {
      f.resize(pc.width, pc.height);
      if (phantom.read(f, std::chrono::milliseconds(100)) != ReadStatus::kFrame) return 1;
    }
    Pipeline pipeline(phantom.intrinsics(), config);
    FrameResult result;
    std::vector<double> times_us;
    std::vector<double> truth[4], measured[4];
    for (std::size_t i = 0; i < input.size(); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      pipeline.process(input[i], true, 0, result);
      const auto t1 = std::chrono::steady_clock::now();
      if (i < 5) continue;  // session start: couch detection and segmentation
      times_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (result.region_count < 2) continue;
      for (int r = 0; r < 2; ++r) {
        truth[r].push_back(input[i].truth[static_cast<std::size_t>(r)]);
        measured[r].push_back(result.regions[static_cast<std::size_t>(r)].displacement_mm);
        truth[2 + r].push_back(input[i].truth[static_cast<std::size_t>(2 + r)]);
        measured[2 + r].push_back(result.regions[static_cast<std::size_t>(r)].volume_ml);
      }
    }
    const double med = test::percentile(times_us, 0.5), p99 = test::percentile(times_us, 0.99),
                 mx = test::percentile(times_us, 1.0);
    std::printf("%4dx%-4d %8zu %10.1f %10.1f %10.1f %11.2f%% %8.3f %8.3f %8.3f %8.3f\n", s[0], s[1], times_us.size(),
                med, p99, mx, 100.0 * med / 50'000.0, test::pearson(truth[0], measured[0]),
                test::pearson(truth[1], measured[1]), test::pearson(truth[2], measured[2]),
                test::pearson(truth[3], measured[3]));
  }
  return 0;
}
