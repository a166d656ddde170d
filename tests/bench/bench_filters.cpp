// Benchmark of the depth filters (core/filters/) on frames of the simulated phantom:
//   1. time per filter (median and p99, microseconds) at several resolutions; each filter
//      runs alone in a FilterChain, "copy" is the chain with every filter off (the copy into
//      the pipeline's working frame, included in every other row);
//   2. flying pixels: share removed by the temporal-variance filter and share of surface
//      pixels lost, for a few windows and thresholds (200x200);
//   3. the pipeline's displacement signals against the phantom's truth with the default
//      chain, with no filters and with each optional filter added (200x200): correlation
//      and the RMS of what the truth does not explain (mm), at the default breathing
//      amplitudes and at 1.5 mm.
// Not a test: timings on a shared VM are noisy.
//   bench_filters [frames_per_resolution] [pipeline_frames]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "core/filters/filter_chain.hpp"
#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/statistics.hpp"

using namespace respgate;

namespace {

// The part of the measured signal that the truth does not explain (mm): the RMS residual
// of the best linear fit measured ~ truth, std(measured) * sqrt(1 - r^2).
double unexplained_mm(const std::vector<double>& measured, const std::vector<double>& truth) {
  double m = 0;
  for (const double x : measured) m += x;
  m /= static_cast<double>(measured.size());
  double s = 0;
  for (const double x : measured) s += (x - m) * (x - m);
  const double r = test::pearson(measured, truth);
  return std::sqrt(s / static_cast<double>(measured.size()) * (1.0 - r * r));
}

struct Named {
  const char* name;
  std::function<void(FilterConfig&)> set;
};

void timings(int frames) {
  const int sizes[][2] = {{176, 144}, {200, 200}, {320, 240}, {512, 424}, {640, 480}};
  const std::vector<Named> filters = {
      {"copy", [](FilterConfig&) {}},
      {"mask", [](FilterConfig& c) { c.mask.enabled = true; }},
      {"temporal_variance", [](FilterConfig& c) { c.temporal_variance.enabled = true; }},
      {"temporal_average", [](FilterConfig& c) { c.temporal_average.enabled = true; }},
      {"mean_5x5", [](FilterConfig& c) { c.mean.enabled = true; }},
      {"bilateral_5x5", [](FilterConfig& c) { c.bilateral.enabled = true; }},
      {"default_chain", [](FilterConfig& c) { c = FilterConfig{}; }},
      {"all_five",
       [](FilterConfig& c) {
         c = FilterConfig{};
         c.temporal_average.enabled = c.mean.enabled = c.bilateral.enabled = true;
       }},
  };
  std::printf("1. time per filter, us (median / p99), %d phantom frames per size\n", frames);
  std::printf("%-18s", "filter");
  for (const auto& s : sizes) std::printf("   %4dx%-4d       ", s[0], s[1]);
  std::printf("\n");
  std::vector<std::vector<Frame>> inputs;
  for (const auto& s : sizes) {
    PhantomConfig pc;
    pc.width = s[0];
    pc.height = s[1];
    pc.realtime_pacing = false;
    SimPhantom phantom(pc);
    std::vector<Frame> in(static_cast<std::size_t>(frames));
    for (auto& f : in) {
      f.resize(pc.width, pc.height);
      if (phantom.read(f, std::chrono::milliseconds(100)) != ReadStatus::kFrame) std::exit(1);
    }
    inputs.push_back(std::move(in));
  }
  for (const auto& f : filters) {
    std::printf("%-18s", f.name);
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      FilterConfig c = FilterConfig::none();
      f.set(c);
      const int w = sizes[k][0], h = sizes[k][1];
      FilterChain chain(c, w, h);
      Frame out;
      out.resize(w, h);
      std::vector<double> us;
      for (const Frame& in : inputs[k]) {
        const auto t0 = std::chrono::steady_clock::now();
        chain.apply(in, out);
        const auto t1 = std::chrono::steady_clock::now();
        us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      }
      // The warm-up; guarded, since erasing past the end would be undefined (and GCC 12 at -O3 warns).
      if (us.size() > 5) us.erase(us.begin(), us.begin() + 5);
      std::printf(" %7.0f / %-7.0f  ", test::percentile(us, 0.5), test::percentile(us, 0.99));
    }
    std::printf("\n");
  }
}

// Flying pixels: the phantom renders each frame with noise and flying pixels, and noise-free
// with and without them (same seed, same random bits per pixel), which tells which pixels fly
// in the frame and by how much.
void flying(int frames) {
  std::printf("\n2. temporal variance on the phantom flying pixels (200x200, %d frames, after the mask)\n", frames);
  std::printf("%6s %9s %12s %14s %14s %16s\n", "frames", "rel_thr", "flying_rm_%", "flying>3s_rm_%", "surface_lost_%",
              "edge_calm_lost_%");
  const int windows[] = {3, 5, 8};
  const double thresholds[] = {4.0, 6.0, 9.0, 16.0};
  for (const int n : windows)
    for (const double thr : thresholds) {
      PhantomConfig pc;
      pc.realtime_pacing = false;
      pc.seed = 11;
      PhantomConfig clean_flying = pc, clean = pc;
      clean_flying.noise_mm_at_ref = 0.0;
      clean.noise_mm_at_ref = 0.0;
      clean.flying_pixel_share = 0.0;
      SimPhantom noisy_src(pc), flying_src(clean_flying), clean_src(clean);
      const int w = pc.width, h = pc.height;
      Frame in, ref_flying, ref, out;
      in.resize(w, h), ref_flying.resize(w, h), ref.resize(w, h), out.resize(w, h);
      FilterConfig c;
      c.temporal_variance.frames = n;
      c.temporal_variance.min_samples = std::min(3, n);
      c.temporal_variance.relative_threshold = thr;
      FilterChain chain(c, w, h);
      long fly = 0, fly_rm = 0, big = 0, big_rm = 0, surf = 0, surf_rm = 0, edge = 0, edge_rm = 0;
      const float unit = pc.depth_unit_mm;
      for (int k = 0; k < frames; ++k) {
        const auto to = std::chrono::milliseconds(10);
        if (noisy_src.read(in, to) != ReadStatus::kFrame || flying_src.read(ref_flying, to) != ReadStatus::kFrame ||
            clean_src.read(ref, to) != ReadStatus::kFrame)
          std::exit(1);
        chain.apply(in, out);
        if (k < n) continue;
        for (int v = 0; v < h; ++v)
          for (int u = 0; u < w; ++u) {
            const std::size_t i = in.index(u, v);
            if (in.depth[i] == 0 || in.amplitude[i] < c.mask.min_amplitude) continue;
            const bool rm = out.depth[i] == 0;
            const double err = std::abs(static_cast<double>(ref_flying.depth[i]) - ref.depth[i]) * unit;
            if (ref_flying.depth[i] != ref.depth[i] && err > 1.0) {
              ++fly, fly_rm += rm;
              if (err > 3.0 * c.temporal_variance.noise.sigma_mm(in.amplitude[i])) ++big, big_rm += rm;
              continue;
            }
            bool is_edge = false;
            const auto step = [&](int du, int dv) {
              const int x = u + du, y = v + dv;
              if (x < 0 || y < 0 || x >= w || y >= h) return;
              if (std::abs(static_cast<double>(ref.depth[ref.index(x, y)]) - ref.depth[i]) * unit > 40.0)
                is_edge = true;
            };
            step(1, 0), step(-1, 0), step(0, 1), step(0, -1);
            if (is_edge)
              ++edge, edge_rm += rm;
            else
              ++surf, surf_rm += rm;
          }
      }
      const auto pct = [](long a, long b) { return b ? 100.0 * static_cast<double>(a) / static_cast<double>(b) : 0.0; };
      std::printf("%6d %9.1f %12.1f %14.1f %14.3f %16.1f\n", n, thr, pct(fly_rm, fly), pct(big_rm, big),
                  pct(surf_rm, surf), pct(edge_rm, edge));
    }
}

void signals(int frames) {
  std::printf(
      "\n3. pipeline displacement vs phantom truth (200x200, %d frames = %.0f s; r = correlation, noise = RMS of the "
      "part the truth does not explain, mm)\n",
      frames, frames / 20.0);
  const std::vector<Named> configs = {
      {"no filters", [](FilterConfig& c) { c = FilterConfig::none(); }},
      {"mask only", [](FilterConfig& c) { c = FilterConfig::none(), c.mask.enabled = true; }},
      {"mask + variance", [](FilterConfig& c) { c.mean.enabled = false; }},
      {"default (mask+var+mean)", [](FilterConfig&) {}},
      {"mask + variance + bilat.", [](FilterConfig& c) { c.mean.enabled = false, c.bilateral.enabled = true; }},
      {"default + temporal avg 4", [](FilterConfig& c) { c.temporal_average.enabled = true; }},
  };
  struct Case {
    const char* name;
    double thorax_mm, abdomen_mm;
  };
  const Case cases[] = {{"thorax 4 / abdomen 8 mm", 4.0, 8.0}, {"thorax 1.5 / abdomen 1.5 mm", 1.5, 1.5}};
  for (const Case& cs : cases) {
    std::printf("%s\n%-26s %9s %9s %9s %9s %10s %9s\n", cs.name, "filters", "r_th_d", "noise_th", "r_ab_d", "noise_ab",
                "median_us", "pts_ab");
    PhantomConfig pc;
    pc.realtime_pacing = false;
    pc.thorax_amplitude_mm = cs.thorax_mm;
    pc.abdomen_amplitude_mm = cs.abdomen_mm;
    SimPhantom phantom(pc);
    std::vector<Frame> input(static_cast<std::size_t>(frames));
    for (auto& f : input) {
      f.resize(pc.width, pc.height);
      if (phantom.read(f, std::chrono::milliseconds(100)) != ReadStatus::kFrame) std::exit(1);
    }
    for (const auto& cfg : configs) {
      PipelineConfig config;
      cfg.set(config.filters);
      Pipeline pipeline(phantom.intrinsics(), config);
      FrameResult result;
      std::vector<double> truth[2], measured[2], us;
      double points = 0;
      for (std::size_t i = 0; i < input.size(); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        pipeline.process(input[i], true, 0, result);
        const auto t1 = std::chrono::steady_clock::now();
        if (i < 10) continue;  // session start, filter windows
        us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        if (result.region_count < 2) continue;
        for (std::size_t r = 0; r < 2; ++r) {
          truth[r].push_back(input[i].truth[r]);
          measured[r].push_back(result.regions[r].displacement_mm);
        }
        points += result.regions[1].valid_points;
      }
      if (truth[0].empty()) {
        std::printf("%-26s no geometry\n", cfg.name);
        continue;
      }
      std::printf("%-26s %9.4f %9.3f %9.4f %9.3f %10.0f %9.0f\n", cfg.name, test::pearson(truth[0], measured[0]),
                  unexplained_mm(measured[0], truth[0]), test::pearson(truth[1], measured[1]),
                  unexplained_mm(measured[1], truth[1]), test::percentile(us, 0.5),
                  points / static_cast<double>(truth[1].size()));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 200;
  const int pipeline_frames = argc > 2 ? std::atoi(argv[2]) : 1200;
  timings(frames);
  flying(60);
  signals(pipeline_frames);
  return 0;
}
