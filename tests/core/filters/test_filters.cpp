// Depth filters (core/filters/): known answers, invalid pixels, flying pixels of the phantom,
// and no allocation in apply().
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "core/filters/filter_chain.hpp"
#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/allocation_counter.hpp"

using namespace respgate;

namespace {

constexpr float kUnit = 0.25f;  // mm per depth LSB

Frame constant_frame(int w, int h, double depth_mm, std::uint16_t amplitude = 2000) {
  Frame f;
  f.resize(w, h);
  f.depth_unit_mm = kUnit;
  for (auto& d : f.depth) d = static_cast<std::uint16_t>(std::lround(depth_mm / kUnit));
  for (auto& a : f.amplitude) a = amplitude;
  return f;
}

std::uint16_t lsb(double mm) { return static_cast<std::uint16_t>(std::lround(mm / kUnit)); }
double mm(std::uint16_t d) { return static_cast<double>(d) * kUnit; }

void add_noise(Frame& f, double sigma_mm, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, sigma_mm);
  for (auto& d : f.depth)
    if (d != 0) d = static_cast<std::uint16_t>(std::lround(std::max(1.0, mm(d) + n(rng)) / kUnit));
}

// Sample standard deviation (mm) of the valid pixels in [u0, u1) x [v0, v1).
double spread_mm(const Frame& f, int u0, int u1, int v0, int v1) {
  double s = 0, s2 = 0;
  int n = 0;
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) {
      const std::uint16_t d = f.depth[f.index(u, v)];
      if (!d) continue;
      s += mm(d), s2 += mm(d) * mm(d), ++n;
    }
  const double mean = s / n;
  return std::sqrt((s2 - n * mean * mean) / (n - 1));
}

// Every spatial/temporal filter alone, through the chain.
FilterConfig only(const char* which) {
  FilterConfig c = FilterConfig::none();
  const std::string w = which;
  if (w == "mean") c.mean.enabled = true;
  if (w == "bilateral") c.bilateral.enabled = true;
  if (w == "average") c.temporal_average.enabled = true;
  if (w == "variance") c.temporal_variance.enabled = true;
  if (w == "mask") c.mask.enabled = true;
  return c;
}

}  // namespace

TEST_CASE("filters: a constant image stays constant, through every filter and the default chain") {
  for (const char* which : {"mask", "variance", "average", "mean", "bilateral", "all", "default"}) {
    INFO(which);
    FilterConfig c = only(which);
    if (std::string(which) == "default") c = FilterConfig{};
    if (std::string(which) == "all") {
      c = FilterConfig{};
      c.mean.enabled = c.bilateral.enabled = c.temporal_average.enabled = true;
    }
    FilterChain chain(c, 40, 30);
    Frame in = constant_frame(40, 30, 1234.5), out = constant_frame(40, 30, 0.0);
    for (std::uint64_t seq = 1; seq <= 8; ++seq) {
      in.seq = seq;
      REQUIRE(chain.apply(in, out));
      CHECK(out.depth == in.depth);
      CHECK(out.amplitude == in.amplitude);
      CHECK(out.seq == seq);
    }
  }
}

TEST_CASE("filters: the input frame is not modified, and a wrong size is refused") {
  FilterConfig c = FilterConfig{};
  c.mean.enabled = true;
  FilterChain chain(c, 20, 20);
  Frame in = constant_frame(20, 20, 1000.0, 10);  // every pixel too dark: the mask removes all
  const Frame copy = in;
  Frame out = constant_frame(20, 20, 0.0);
  REQUIRE(chain.apply(in, out));
  CHECK(in.depth == copy.depth);
  CHECK(std::all_of(out.depth.begin(), out.depth.end(), [](std::uint16_t d) { return d == 0; }));
  Frame wrong = constant_frame(21, 20, 1000.0);
  CHECK_FALSE(chain.apply(wrong, out));
  CHECK_THROWS_AS(FilterChain(
                      [] {
                        FilterConfig b;
                        b.mask.min_depth_mm = 9000.0;
                        return b;
                      }(),
                      20, 20),
                  std::invalid_argument);
  CHECK(FilterConfig{}.check().empty());
}

TEST_CASE("filters: the invalid-pixel mask removes dark, saturated and out-of-range pixels only") {
  InvalidMaskParams p;
  p.min_amplitude = 50;
  p.saturation_amplitude = 4000;
  p.min_depth_mm = 500.0;
  p.max_depth_mm = 2000.0;
  Frame f = constant_frame(6, 1, 1000.0, 1000);
  f.amplitude[0] = 49;        // too dark
  f.amplitude[1] = 4000;      // saturated
  f.depth[2] = lsb(499.75);   // too near
  f.depth[3] = lsb(2000.25);  // too far
  f.depth[4] = lsb(2000.0);   // at the limit: kept
  f.amplitude[5] = 50;        // at the limit: kept
  CHECK(InvalidMaskFilter(p).apply(f) == 4);
  CHECK(f.depth == std::vector<std::uint16_t>{0, 0, 0, 0, lsb(2000.0), lsb(1000.0)});
}

TEST_CASE("filters: 5x5 mean of a known pattern, with invalid pixels and an edge") {
  MeanFilterParams p;
  p.enabled = true;
  p.edge_mm = 30.0;
  SECTION("checkerboard of 1000 and 1010 mm: 13 of one and 12 of the other") {
    Frame f = constant_frame(9, 9, 0.0);
    for (int v = 0; v < 9; ++v)
      for (int u = 0; u < 9; ++u) f.depth[f.index(u, v)] = (u + v) % 2 ? lsb(1010.0) : lsb(1000.0);
    MeanFilter(p, 9, 9).apply(f);
    // Centre (4, 4) is 1000: (13 * 1000 + 12 * 1010) / 25 = 1004.8 mm = 4019.2 LSB -> 4019.
    CHECK(f.depth[f.index(4, 4)] == 4019);
    // (4, 3) is 1010: (13 * 1010 + 12 * 1000) / 25 = 1005.2 mm = 4020.8 -> 4021.
    CHECK(f.depth[f.index(4, 3)] == 4021);
    // Corner (0, 0): a 3x3 window, 5 of 1000 and 4 of 1010: 1004.444 mm = 4017.8 -> 4018.
    CHECK(f.depth[f.index(0, 0)] == 4018);
  }
  SECTION("a plane stays a plane; invalid pixels stay invalid and never contribute") {
    Frame f = constant_frame(12, 12, 0.0);
    for (int v = 0; v < 12; ++v)
      for (int u = 0; u < 12; ++u) f.depth[f.index(u, v)] = static_cast<std::uint16_t>(4000 + 2 * u + 3 * v);
    const Frame before = f;
    f.depth[f.index(5, 5)] = 0;
    MeanFilter(p, 12, 12).apply(f);
    CHECK(f.depth[f.index(5, 5)] == 0);
    // Interior pixels: the window is symmetric except for the hole, whose absence biases
    // the mean by at most (slope across it) / 24, below one LSB here.
    for (int v = 2; v < 10; ++v)
      for (int u = 2; u < 10; ++u)
        if (u != 5 || v != 5) CHECK(std::abs(f.depth[f.index(u, v)] - before.depth[before.index(u, v)]) <= 1);
  }
  SECTION("a 100 mm step is not smeared") {
    Frame f = constant_frame(10, 10, 1000.0);
    for (int v = 0; v < 10; ++v)
      for (int u = 5; u < 10; ++u) f.depth[f.index(u, v)] = lsb(1100.0);
    MeanFilter(p, 10, 10).apply(f);
    for (int v = 0; v < 10; ++v)
      for (int u = 0; u < 10; ++u) CHECK(f.depth[f.index(u, v)] == (u < 5 ? lsb(1000.0) : lsb(1100.0)));
  }
  SECTION("flat noise falls by 5 (25 pixels)") {
    std::mt19937 rng(1);
    Frame f = constant_frame(100, 100, 1000.0);
    add_noise(f, 4.0, rng);
    const double before = spread_mm(f, 2, 98, 2, 98);
    MeanFilter(p, 100, 100).apply(f);
    const double after = spread_mm(f, 2, 98, 2, 98);
    INFO(before << " -> " << after << " mm");
    CHECK(before / after == Approx(5.0).epsilon(0.08));
  }
}

namespace {
// The mean filter's definition, plainly: each valid pixel becomes the rounded mean of the
// valid pixels of its clamped window within edge LSB of it.
std::vector<std::uint16_t> reference_mean(const Frame& f, int r, int edge) {
  std::vector<std::uint16_t> out = f.depth;
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u) {
      const int c = f.depth[f.index(u, v)];
      if (c == 0) continue;
      long sum = 0, count = 0;
      for (int y = std::max(v - r, 0); y <= std::min(v + r, f.height - 1); ++y)
        for (int x = std::max(u - r, 0); x <= std::min(u + r, f.width - 1); ++x) {
          const int d = f.depth[f.index(x, y)];
          if (d != 0 && std::abs(d - c) <= edge) sum += d, ++count;
        }
      out[f.index(u, v)] = static_cast<std::uint16_t>((sum + count / 2) / count);
    }
  return out;
}
}  // namespace

TEST_CASE("filters: the fast mean filter equals the plain definition on random frames with holes and edges") {
  // Each vector path (AVX2 where this CPU has it, SSE2, none) on the same frames.
  const auto vectors = GENERATE(MeanFilterVectors::kWidest, MeanFilterVectors::kSse2, MeanFilterVectors::kNone);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> size(1, 40), radius(0, MeanFilterParams::kMaxRadius), pct(0, 100);
  const double edges_mm[] = {0.0, 0.25, 5.0, 30.0, 200.0, 1e6};
  int frames = 0, edge_pixels = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int w = size(rng), h = size(rng), r = trial < 30 ? 2 : radius(rng);
    MeanFilterParams p;
    p.radius = r;
    p.edge_mm = edges_mm[trial % 6];
    Frame f = constant_frame(w, h, 0.0);
    // A tilted surface with noise, one or two depth steps, holes, and now and then extreme
    // depths (1 and 65535 LSB) so that sums, wrap-around and the edge compare are exercised.
    const double base = 500.0 + 5000.0 * pct(rng) / 100.0, noise = 0.1 * pct(rng), step = 2.0 * pct(rng);
    const int hole_pct = trial % 5 == 0 ? 60 : pct(rng) / 4, step_u = size(rng) % std::max(w, 1);
    std::normal_distribution<double> n(0.0, noise);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        double d = base + 0.7 * u - 0.4 * v + n(rng) + (u >= step_u ? step : 0.0) + (v > h / 2 ? -0.5 * step : 0.0);
        std::uint16_t q = lsb(std::clamp(d, 0.25, 16000.0));
        if (pct(rng) < hole_pct) q = 0;
        if (trial % 7 == 0 && pct(rng) < 3) q = pct(rng) < 50 ? 1 : 65535;
        f.depth[f.index(u, v)] = q;
      }
    const int edge = static_cast<int>(std::min(std::floor(p.edge_mm / kUnit), 65535.0));
    const std::vector<std::uint16_t> expected = reference_mean(f, r, edge);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        if (f.depth[f.index(u, v)] != 0 && step > 4.0 * p.edge_mm) ++edge_pixels;
    MeanFilter filter(p, w, h, vectors);
    REQUIRE(filter.apply(f));
    INFO("vectors " << static_cast<int>(vectors) << ", trial " << trial << ": " << w << "x" << h << ", radius " << r
                    << ", edge " << p.edge_mm << " mm");
    CHECK(f.depth == expected);
    ++frames;
  }
  CHECK(frames == 300);
  CHECK(edge_pixels > 0);  // some frames had steps well beyond the edge threshold
}

TEST_CASE("filters: bilateral keeps a step edge within 1 mm and smooths flat noise by the expected factor") {
  BilateralParams p;
  p.enabled = true;
  p.radius = 2;
  p.sigma_spatial_px = 1.5;
  p.sigma_range_mm = 10.0;
  const int w = 120, h = 120;
  BilateralFilter filter(p, w, h);
  const auto step_frame = [&] {
    Frame f = constant_frame(w, h, 1000.0);
    for (int v = 0; v < h; ++v)
      for (int u = w / 2; u < w; ++u) f.depth[f.index(u, v)] = lsb(1100.0);
    return f;
  };
  SECTION("noise-free step: every pixel keeps its side's depth") {
    Frame f = step_frame();
    filter.apply(f);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) CHECK(std::abs(mm(f.depth[f.index(u, v)]) - (u < w / 2 ? 1000.0 : 1100.0)) <= 1.0);
  }
  SECTION("noisy step: the columns next to the edge keep their mean, flat parts are smoothed") {
    std::mt19937 rng(2);
    Frame f = step_frame();
    add_noise(f, 1.0, rng);
    const double before = spread_mm(f, 2, w / 2 - 3, 2, h - 2);
    filter.apply(f);
    const double after = spread_mm(f, 2, w / 2 - 3, 2, h - 2);
    const double expected = filter.flat_noise_factor();  // 0.19 for sigma 1.5 px in 5x5
    INFO("noise " << before << " -> " << after << " mm, expected factor " << expected);
    CHECK(after / before == Approx(expected).epsilon(0.1));
    for (int u = w / 2 - 3; u < w / 2 + 3; ++u) {
      double s = 0;
      for (int v = 0; v < h; ++v) s += mm(f.depth[f.index(u, v)]);
      INFO("column " << u);
      CHECK(std::abs(s / h - (u < w / 2 ? 1000.0 : 1100.0)) <= 1.0);
    }
  }
  SECTION("invalid pixels stay invalid and never contribute") {
    Frame f = constant_frame(w, h, 1000.0);
    std::mt19937 rng(3);
    for (auto& d : f.depth)
      if (rng() % 10 == 0) d = 0;
    const Frame before = f;
    filter.apply(f);
    CHECK(f.depth == before.depth);
  }
}

TEST_CASE("filters: invalid pixels stay invalid and never contribute, in every filter") {
  for (const char* which : {"variance", "average", "mean", "bilateral"}) {
    INFO(which);
    FilterChain chain(only(which), 50, 50);
    std::mt19937 rng(4);
    Frame in = constant_frame(50, 50, 1500.0), out;
    out.resize(50, 50);
    for (std::uint64_t seq = 1; seq <= 10; ++seq) {
      in = constant_frame(50, 50, 1500.0);
      in.seq = seq;
      for (auto& d : in.depth)
        if (rng() % 7 == 0) d = 0;
      REQUIRE(chain.apply(in, out));
      CHECK(out.depth == in.depth);  // zeros where zeros were, 1500 mm everywhere else
    }
  }
}

TEST_CASE("filters: temporal average of a noisy constant sequence reduces sigma by about sqrt(N)") {
  for (const int n : {4, 8}) {
    INFO("N = " << n);
    TemporalAverageParams p;
    p.enabled = true;
    p.frames = n;
    p.reset_mm = 50.0;
    TemporalAverageFilter filter(p, 100, 100);
    std::mt19937 rng(5);
    double before = 0, after = 0;
    int measured = 0;
    for (int k = 0; k < 3 * n; ++k) {
      Frame f = constant_frame(100, 100, 1200.0);
      add_noise(f, 5.0, rng);
      const double raw = spread_mm(f, 0, 100, 0, 100);
      filter.apply(f);
      if (k < n - 1) continue;  // the window fills
      before += raw, after += spread_mm(f, 0, 100, 0, 100), ++measured;
    }
    INFO(before / measured << " -> " << after / measured << " mm");
    CHECK(before / after == Approx(std::sqrt(static_cast<double>(n))).epsilon(0.08));
  }
}

TEST_CASE("filters: temporal average follows a scene change at once and resets on a sequence jump") {
  FilterConfig c = only("average");
  c.temporal_average.frames = 8;
  FilterChain chain(c, 10, 10);
  Frame in = constant_frame(10, 10, 1000.0), out;
  out.resize(10, 10);
  for (std::uint64_t seq = 1; seq <= 8; ++seq) in.seq = seq, chain.apply(in, out);
  in = constant_frame(10, 10, 1100.0);  // the scene moved by 100 mm (> reset_mm)
  in.seq = 9;
  chain.apply(in, out);
  CHECK(out.depth == in.depth);
  in = constant_frame(10, 10, 1090.0);  // 10 mm (< reset_mm): averaged with the history
  in.seq = 10;
  chain.apply(in, out);
  CHECK(mm(out.depth[0]) == Approx(1095.0).margin(0.25));
  in.seq = 100;  // a jump longer than the window: history dropped
  chain.apply(in, out);
  CHECK(out.depth == in.depth);
}

TEST_CASE("filters: temporal variance removes a pixel that jumps and keeps one that only has noise") {
  TemporalVarianceParams p;  // relative, 4 sigma^2, 8 frames
  TemporalVarianceFilter filter(p, 2, 1);
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0.0, 1.0);
  int kept_noisy = 0, removed_jumping = 0;
  for (int k = 0; k < 200; ++k) {
    Frame f = constant_frame(2, 1, 1000.0, 3000);  // sigma 6 mm at amplitude 3000
    f.depth[0] = lsb(1000.0 + 6.0 * noise(rng));
    f.depth[1] = lsb(k % 3 == 0 ? 1100.0 : 1000.0 + 6.0 * noise(rng));  // flies every third frame
    filter.apply(f);
    if (k < 8) continue;
    kept_noisy += f.depth[0] != 0;
    removed_jumping += f.depth[1] == 0;
  }
  CHECK(kept_noisy == 192);
  CHECK(removed_jumping == 192);
  // Absolute mode: 400 mm^2; noise of 40 mm (variance 1600) is mostly removed, whatever the
  // amplitude (the 5-frame variance exceeds a quarter of its expectation 91 % of the time).
  p.mode = VarianceThreshold::kAbsolute;
  TemporalVarianceFilter absolute(p, 1, 1);
  int removed = 0;
  for (int k = 0; k < 50; ++k) {
    Frame f = constant_frame(1, 1, 2000.0, 500);
    f.depth[0] = lsb(2000.0 + 40.0 * noise(rng));
    absolute.apply(f);
    removed += k >= 5 && f.depth[0] == 0;
  }
  CHECK(removed > 35);
}

TEST_CASE("filters: the temporal variance's vector path equals its plain loop, frame after frame") {
  // Random depths with holes, extreme values (1 and 65535 LSB, where the sums are largest),
  // steady and jumping pixels, the longest window, both threshold modes; odd sizes leave a
  // remainder for the plain loop.
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> pct(0, 99), depth(1, 65535), amp(0, 65535);
  for (const auto mode : {VarianceThreshold::kRelative, VarianceThreshold::kAbsolute}) {
    for (const int frames : {2, 8, TemporalVarianceParams::kMaxFrames}) {
      TemporalVarianceParams p;
      p.mode = mode;
      p.frames = frames;
      p.min_samples = std::min(3, frames);
      const int w = 37, h = 5;
      TemporalVarianceFilter widest(p, w, h, VarianceVectors::kWidest), plain(p, w, h, VarianceVectors::kNone);
      std::size_t removed = 0;
      for (int k = 0; k < 3 * frames + 10; ++k) {
        Frame f = constant_frame(w, h, 1000.0, 3000);
        for (std::size_t i = 0; i < f.depth.size(); ++i) {
          const int roll = pct(rng);
          const int value = roll < 10   ? 0
                            : roll < 15 ? 65535
                            : roll < 18 ? 1
                            : roll < 60 ? lsb(1000.0 + static_cast<double>(i % 7))
                                        : depth(rng);
          f.depth[i] = static_cast<std::uint16_t>(value);
          f.amplitude[i] = static_cast<std::uint16_t>(roll < 5 ? 0 : amp(rng));
        }
        Frame g = f;
        REQUIRE(widest.apply(f));
        REQUIRE(plain.apply(g));
        INFO("mode " << static_cast<int>(mode) << ", frames " << frames << ", frame " << k);
        REQUIRE(f.depth == g.depth);
        REQUIRE(widest.last_removed() == plain.last_removed());
        removed += plain.last_removed();
      }
      CHECK(removed > 0);  // the threshold was crossed: both paths decided something
    }
  }
}

// The phantom renders the same frame three ways with the same seed: with noise and flying
// pixels (the input), and noise-free with and without flying pixels (which pixels fly in
// this frame, and by how much). Every pixel draws the same random bits in all three.
TEST_CASE("filters: the temporal-variance filter removes most flying pixels of the phantom and few surface pixels") {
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
  // The defaults, with the threshold at 4 sigma^2: the phantom's noise matches the noise model
  // exactly here. (The default, 16, leaves room for a camera noisier than its model: random
  // valid pixels lost every frame would riddle the volume signal with holes.)
  FilterConfig config;
  config.temporal_variance.relative_threshold = 4.0;
  FilterChain chain(config, w, h);
  const DepthNoiseModel noise;
  long flying = 0, flying_removed = 0, flying_big = 0, flying_big_removed = 0;
  long surface = 0, surface_lost = 0, edge_calm = 0, edge_calm_lost = 0;
  for (int k = 0; k < 60; ++k) {
    REQUIRE(noisy_src.read(in, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    REQUIRE(flying_src.read(ref_flying, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    REQUIRE(clean_src.read(ref, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    REQUIRE(chain.apply(in, out));
    if (k < FilterConfig{}.temporal_variance.frames) continue;  // the window fills
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const std::size_t i = in.index(u, v);
        if (in.depth[i] == 0 || in.amplitude[i] < FilterConfig{}.mask.min_amplitude) continue;  // invalid anyway
        const bool removed = out.depth[i] == 0;
        const double error_mm = std::abs(mm(ref_flying.depth[i]) - mm(ref.depth[i]));
        if (ref_flying.depth[i] != ref.depth[i] && error_mm > 1.0) {
          ++flying, flying_removed += removed;
          // "big": an error beyond 3 sigma of the pixel's noise, i.e. one a fit would notice.
          if (error_mm > 3.0 * noise.sigma_mm(in.amplitude[i])) ++flying_big, flying_big_removed += removed;
          continue;
        }
        // Not flying now: a surface pixel, or an edge pixel that may fly in other frames.
        bool edge = false;
        const auto step = [&](int du, int dv) {
          const int x = u + du, y = v + dv;
          if (x < 0 || y < 0 || x >= w || y >= h) return;
          if (std::abs(mm(ref.depth[ref.index(x, y)]) - mm(ref.depth[i])) > 40.0) edge = true;
        };
        step(1, 0), step(-1, 0), step(0, 1), step(0, -1);
        if (edge)
          ++edge_calm, edge_calm_lost += removed;
        else
          ++surface, surface_lost += removed;
      }
  }
  const double removed_share = static_cast<double>(flying_removed) / static_cast<double>(flying);
  const double big_removed_share = static_cast<double>(flying_big_removed) / static_cast<double>(flying_big);
  const double surface_lost_share = static_cast<double>(surface_lost) / static_cast<double>(surface);
  const double edge_lost_share = static_cast<double>(edge_calm_lost) / static_cast<double>(edge_calm);
  std::printf(
      "temporal variance on the phantom (52 frames, 200x200): flying pixels removed %.1f%% (%ld of %ld), "
      "those off by > 3 sigma %.1f%% (%ld of %ld); surface pixels lost %.3f%% (%ld of %ld); edge pixels not "
      "flying in that frame lost %.1f%% (%ld of %ld)\n",
      100.0 * removed_share, flying_removed, flying, 100.0 * big_removed_share, flying_big_removed, flying_big,
      100.0 * surface_lost_share, surface_lost, surface, 100.0 * edge_lost_share, edge_calm_lost, edge_calm);
  CHECK(flying > 1000);
  CHECK(big_removed_share > 0.9);
  CHECK(removed_share > 0.7);  // those off by 1 mm to 3 sigma are hard to tell from noise
  CHECK(surface_lost_share < 0.005);
}

TEST_CASE("filters: apply() does not allocate, for every filter and the pipeline's chain") {
  FilterConfig c = FilterConfig{};
  c.mean.enabled = c.bilateral.enabled = c.temporal_average.enabled = true;
  PhantomConfig pc;
  pc.realtime_pacing = false;
  SimPhantom phantom(pc);
  FilterChain chain(c, pc.width, pc.height);
  Frame in, out;
  in.resize(pc.width, pc.height);
  out.resize(pc.width, pc.height);
  for (int k = 0; k < 3; ++k) {
    REQUIRE(phantom.read(in, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
    t_allocations = 0;
    t_count_allocations = true;
    chain.apply(in, out);
    t_count_allocations = false;
#ifndef RESPGATE_TEST_SANITIZED
    CHECK(t_allocations == 0);
#endif
  }
}

namespace {
// Whether the upper halves of the AVX registers are in use (XINUSE bit 2, XGETBV with ECX = 1):
// left dirty, every later SSE instruction pays a transition penalty. -1: not readable here.
int avx_upper_state_in_use() {
#if defined(__x86_64__)
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  __asm__("cpuid" : "=a"(eax), "=b"(ebx), "=c"(ecx), "=d"(edx) : "a"(0xD), "c"(1));
  if ((eax & 0x4u) == 0 || !__builtin_cpu_supports("avx2")) return -1;  // no XGETBV with ECX = 1, or no AVX2 path
  unsigned lo = 0, hi = 0;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(1));
  return (lo >> 2) & 1u;
#else
  return -1;
#endif
}
}  // namespace

TEST_CASE("filters: the AVX2 paths leave the upper register halves clean for the code after them") {
  if (avx_upper_state_in_use() < 0) {
    WARN("skipped: this CPU has no AVX2 path or cannot report the AVX state");
    return;
  }
  Frame f = constant_frame(37, 11, 1000.0);
  MeanFilter mean(MeanFilterParams{}, 37, 11, MeanFilterVectors::kWidest);
  TemporalVarianceFilter variance(TemporalVarianceParams{}, 37, 11, VarianceVectors::kWidest);
  for (int k = 0; k < 4; ++k) {
    const bool ok = variance.apply(f);
    const int after_variance = avx_upper_state_in_use();
    const bool ok_mean = mean.apply(f);
    const int after_mean = avx_upper_state_in_use();
    REQUIRE(ok);
    REQUIRE(ok_mean);
    CHECK(after_variance == 0);
    CHECK(after_mean == 0);
  }
}
