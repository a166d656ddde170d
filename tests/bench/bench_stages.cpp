// Benchmark: the time of each pipeline stage, as Pipeline::process() runs
// them, on frames of the simulated phantom at 176x144, 200x200, 320x240, 512x424 and
// 640x480: median and 99th percentile per stage (microseconds), the whole process() and its
// share of the 20 Hz frame period (50 ms), and the heap allocations counted in the
// steady-state process() calls (must be 0).
//   1. the default configuration (PipelineConfig{}: default filter chain, no calibration);
//   2. the same with the distance calibration (built on the phantom's boards, few frames per
//      board: only its cost matters here), the calibration stage reported separately.
// Stage times come from Pipeline::set_stage_times (a clock read per stage). It is on for
// every other frame; the whole-frame figures are from the frames in between, with the
// timing hook off. Frames are rendered between process() calls (not timed, not counted).
// The first frames (session start: couch detection, segmentation, filter warm-up) are not
// counted. Not a test: timings on a shared machine are noisy; repeat and compare medians.
//   bench_stages [frames_per_resolution=300] [calibration=1] [sizes=176x144,200x200,320x240,512x424,640x480]
// e.g. `bench_stages 300 0 200x200,640x480`: the two sizes of the speed targets, no calibration.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_calibration.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/statistics.hpp"

using namespace respgate;

namespace {

constexpr int kDefaultSizes[][2] = {{176, 144}, {200, 200}, {320, 240}, {512, 424}, {640, 480}};
constexpr int kMaxSizes = 8;
int g_sizes[kMaxSizes][2] = {};  // the sizes measured: the defaults or the command line's
int g_size_count = 0;

// "WxH,WxH,...": false when malformed or too many.
bool parse_sizes(const char* text) {
  g_size_count = 0;
  for (const char* p = text; *p != '\0';) {
    int w = 0, h = 0, used = 0;
    if (g_size_count == kMaxSizes || std::sscanf(p, "%dx%d%n", &w, &h, &used) != 2 || w < 32 || h < 32) return false;
    g_sizes[g_size_count][0] = w;
    g_sizes[g_size_count][1] = h;
    ++g_size_count;
    p += used;
    if (*p == ',') ++p;
  }
  return g_size_count > 0;
}
constexpr int kWarmupFrames = 20;  // after the session geometry is established
constexpr double kFramePeriodUs = 50'000.0;

// Rows of the table: the pipeline's stages, the filter chain's steps inside "filters".
struct Row {
  const char* name;
  bool filter_step;  // index into FilterStageTimes, else into PipelineStageTimes
  int index;
};
constexpr Row kRows[] = {
    {"calibration", false, PipelineStageTimes::kCalibration},
    {"filters", false, PipelineStageTimes::kFilters},
    {"  copy", true, FilterStageTimes::kCopy},
    {"  bin", true, FilterStageTimes::kBin},
    {"  mask", true, FilterStageTimes::kMask},
    {"  temporal_variance", true, FilterStageTimes::kTemporalVariance},
    {"  temporal_average", true, FilterStageTimes::kTemporalAverage},
    {"  mean", true, FilterStageTimes::kMean},
    {"  bilateral", true, FilterStageTimes::kBilateral},
    {"point_cloud", false, PipelineStageTimes::kPointCloud},
    {"couch_check", false, PipelineStageTimes::kCouchCheck},
    {"region_signals", false, PipelineStageTimes::kRegions},
    {"breathing_analysis", false, PipelineStageTimes::kAnalysis},
    {"gate", false, PipelineStageTimes::kGate},
};
constexpr int kRowCount = static_cast<int>(std::size(kRows));

struct Figures {
  bool ok = false;
  std::vector<double> stage_us[kRowCount];
  std::vector<double> whole_us;
  long allocations = 0;
  std::size_t counted_calls = 0;
};

Figures run(const PhantomConfig& camera, const PipelineConfig& config, int frames) {
  Figures fig;
  PhantomConfig pc = camera;
  pc.realtime_pacing = false;
  SimPhantom phantom(pc);
  Pipeline pipeline(phantom.intrinsics(), config);
  PipelineStageTimes times;
  Frame frame;
  frame.resize(phantom.intrinsics().width, phantom.intrinsics().height);
  FrameResult result;
  int steady = -kWarmupFrames;
  for (int k = 0; fig.whole_us.size() + fig.stage_us[0].size() < static_cast<std::size_t>(frames); ++k) {
    if (k > frames + 200) return fig;  // the session geometry was never established
    if (phantom.read(frame, std::chrono::seconds(1)) != ReadStatus::kFrame) return fig;
    const bool timed_stages = (k % 2) == 0;
    pipeline.set_stage_times(timed_stages ? &times : nullptr);
    const bool counted = steady >= 0;
#ifndef RESPGATE_TEST_SANITIZED
    t_allocations = 0;
    t_count_allocations = counted;
#endif
    const auto t0 = std::chrono::steady_clock::now();
    pipeline.process(frame, true, 0, result);
    const auto t1 = std::chrono::steady_clock::now();
#ifndef RESPGATE_TEST_SANITIZED
    t_count_allocations = false;
    if (counted) fig.allocations += t_allocations;
#endif
    if (!pipeline.geometry()) continue;
    if (!counted) {
      ++steady;
      continue;
    }
    ++fig.counted_calls;
    if (timed_stages) {
      for (int r = 0; r < kRowCount; ++r) {
        const Row& row = kRows[r];
        const std::int64_t ns = row.filter_step ? times.filters.ns[static_cast<std::size_t>(row.index)]
                                                : times.ns[static_cast<std::size_t>(row.index)];
        fig.stage_us[r].push_back(static_cast<double>(ns) / 1000.0);
      }
    } else {
      fig.whole_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
  }
  fig.ok = true;
  return fig;
}

std::string cell(const std::vector<double>& us) {
  if (us.empty()) return "-";
  const double med = test::percentile(us, 0.5), p99 = test::percentile(us, 0.99);
  if (p99 <= 0.0) return "off";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.1f / %.1f", med, p99);
  return buf;
}

void print_table(const char* title, const Figures (&all)[kMaxSizes], bool with_calibration) {
  const std::span<const Figures> figs(all, static_cast<std::size_t>(g_size_count));
  std::printf("\n%s\n", title);
  std::printf("%-22s", "stage (us, med / p99)");
  for (int s = 0; s < g_size_count; ++s)
    std::printf(" %17s", (std::to_string(g_sizes[s][0]) + "x" + std::to_string(g_sizes[s][1])).c_str());
  std::printf("\n");
  for (int r = 0; r < kRowCount; ++r) {
    if (!with_calibration && kRows[r].index == PipelineStageTimes::kCalibration && !kRows[r].filter_step) continue;
    // Rows of filter steps that are off at every size are left out.
    bool any = false;
    for (const Figures& f : figs)
      if (f.ok && !f.stage_us[r].empty() && test::percentile(f.stage_us[r], 1.0) > 0.0) any = true;
    if (!any) continue;
    std::printf("%-22s", kRows[r].name);
    for (const Figures& f : figs) std::printf(" %17s", f.ok ? cell(f.stage_us[r]).c_str() : "failed");
    std::printf("\n");
  }
  std::printf("%-22s", "whole process()");
  for (const Figures& f : figs) std::printf(" %17s", f.ok ? cell(f.whole_us).c_str() : "failed");
  std::printf("\n%-22s", "share of 50 ms");
  for (const Figures& f : figs) {
    char buf[48] = "-";
    if (f.ok && !f.whole_us.empty())
      std::snprintf(buf, sizeof buf, "%.2f%% / %.2f%%", 100.0 * test::percentile(f.whole_us, 0.5) / kFramePeriodUs,
                    100.0 * test::percentile(f.whole_us, 0.99) / kFramePeriodUs);
    std::printf(" %17s", buf);
  }
  std::printf("\n%-22s", "allocations/calls");
  for (const Figures& f : figs) {
#ifndef RESPGATE_TEST_SANITIZED
    const std::string a = std::to_string(f.allocations) + "/" + std::to_string(f.counted_calls);
#else
    const std::string a = "n/a (sanitizer)";
#endif
    std::printf(" %17s", a.c_str());
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(std::atoi(argv[1]), 10) : 300;
  const bool with_calibration = argc > 2 ? std::atoi(argv[2]) != 0 : true;
  if (argc > 3) {
    if (!parse_sizes(argv[3])) {
      std::fprintf(stderr, "bench_stages: sizes as WxH[,WxH...] (at most %d), not '%s'\n", kMaxSizes, argv[3]);
      return 2;
    }
  } else {
    for (const auto& s : kDefaultSizes) {
      g_sizes[g_size_count][0] = s[0];
      g_sizes[g_size_count][1] = s[1];
      ++g_size_count;
    }
  }
  std::printf(
      "bench_stages: %d steady-state frames per size (stage times from half of them, whole process() from the other "
      "half)\n",
      frames);
  bool all_ok = true;
  long allocations = 0;

  Figures plain[kMaxSizes];
  for (int s = 0; s < g_size_count; ++s) {
    PhantomConfig pc;
    pc.width = g_sizes[s][0];
    pc.height = g_sizes[s][1];
    plain[s] = run(pc, PipelineConfig{}, frames);
    all_ok = all_ok && plain[s].ok;
    allocations += plain[s].allocations;
  }
  print_table("1. default configuration (PipelineConfig{}: mask, temporal variance, 5x5 mean; no calibration)", plain,
              false);

  if (with_calibration) {
    Figures calibrated[kMaxSizes];
    for (int s = 0; s < g_size_count; ++s) {
      SimCalibrationParams p;
      p.camera.width = g_sizes[s][0];
      p.camera.height = g_sizes[s][1];
      p.camera.raw_phase = true;
      p.camera.intensity_bias_mm = 30.0;
      p.frames_per_board = 3;
      std::string error;
      const auto cal = calibrate_on_phantom(p, error);
      if (!cal) {
        std::fprintf(stderr, "calibration at %dx%d failed: %s\n", g_sizes[s][0], g_sizes[s][1], error.c_str());
        all_ok = false;
        continue;
      }
      PipelineConfig config;
      config.calibration = std::make_shared<const DistanceCalibration>(*cal);
      calibrated[s] = run(p.camera, config, frames);
      all_ok = all_ok && calibrated[s].ok;
      allocations += calibrated[s].allocations;
    }
    print_table(
        "2. with the distance calibration (8 levels x 3 distances, 10x10 blocks; raw-phase phantom with intensity "
        "bias)",
        calibrated, true);
  }
#ifndef RESPGATE_TEST_SANITIZED
  std::printf("\nallocation check: %s (%ld allocations in the steady-state process() calls)\n",
              allocations == 0 ? "PASS" : "FAIL", allocations);
#endif
  if (!all_ok) std::printf("some runs failed (no session geometry, or the phantom stopped)\n");
  return all_ok && allocations == 0 ? 0 : 1;
}
