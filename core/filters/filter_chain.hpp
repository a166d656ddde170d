#pragma once
// The depth filters, in one configurable chain that the Pipeline applies to every frame
// before the point cloud. Order (fixed):
//   0. binning                  (large cameras only; the mask's rule applied within it)
//   1. invalid-pixel mask       (low amplitude, saturation, depth out of range)
//   2. temporal variance        (flying pixels; on the raw depth, before any smoothing
//                                mixes a flying pixel into its neighbours)
//   3. temporal average         (per pixel, last N frames)
//   4. 5x5 mean                 (edge-preserving)
//   5. bilateral
// Each step only sees what the steps before it left valid; no step makes an invalid pixel
// valid.
//
// Defaults (FilterConfig{}), and why:
//   binning auto (2x2 above 320x240 pixels, see binning.hpp): a 640x480 frame costs 12 ms
//     unbinned and about 3.5 ms binned (bench_stages), with no loss in the breathing signals
//     (bench_pipeline); the steps after it work on the binned image.
//   mask on: costs nothing and keeps dark, saturated and impossible pixels out of every
//     later step (the point cloud applies the same min_amplitude again).
//   temporal variance on (8 frames, variance > 4 sigma(a)^2): flying pixels at the torso's
//     and couch's edges are errors of tens to hundreds of mm; removing them adds no delay
//     (the filter never changes a depth). On the phantom it removes 91 % of the flying
//     pixels that are off by more than 3 sigma and loses 0.02 % of the surface pixels
//     (test_filters, bench_filters); the thorax correlation rises 0.955 -> 0.957 (4 mm)
//     and 0.775 -> 0.787 (1.5 mm).
//   5x5 mean on (edge threshold 30 mm): the brief suggested off, the measurement says on.
//     On the phantom (200x200, 60 s) it lowers the unexplained noise of the displacement
//     from 0.197 to 0.170 mm (thorax) and 0.190 to 0.174 mm (abdomen), raises the thorax
//     correlation at 1.5 mm from 0.787 to 0.837 and the volume correlations (bench_pipeline)
//     at every size, with no delay and no smeared edges, for about 0.14 ms per frame at
//     200x200 and 1.3 ms at 640x480 (tests/bench/bench_stages; SSE2, see mean_filter.hpp).
//     Probably it helps although the regions fit planes to thousands of points because region
//     membership (height above the couch) and the volume triangles are decided per pixel,
//     and those decisions are less noisy on smoothed depth.
//   bilateral off: it helps less than the mean (noise 0.180 vs 0.170 mm) at ~25x the cost;
//     use it instead of the mean when edges must stay sharper than edge_mm.
//   temporal average off: it delays the breathing curve by (N - 1) / 2 frames (75 ms at
//     N = 4, 20 Hz) against the 100 ms budget for the gating chain; on the phantom it
//     lowers the abdomen correlation at 8 mm (0.990 -> 0.983) because of that lag.
// The chain owns every buffer (sized at construction for one image size); apply() does not
// allocate. Same input sequence, same output (integer arithmetic except the bilateral's
// float weights, which are deterministic on one build).
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "core/camera/frame.hpp"
#include "core/filters/bilateral_filter.hpp"
#include "core/filters/binning.hpp"
#include "core/filters/invalid_mask.hpp"
#include "core/filters/mean_filter.hpp"
#include "core/filters/temporal_average.hpp"
#include "core/filters/temporal_variance.hpp"

namespace respgate {

struct FilterConfig {
  BinningParams binning;
  InvalidMaskParams mask;
  TemporalVarianceParams temporal_variance;
  TemporalAverageParams temporal_average;
  MeanFilterParams mean;
  BilateralParams bilateral;

  // Empty when usable, otherwise what is wrong (the chain's constructor throws it).
  [[nodiscard]] std::string check() const;
  // Everything off (for comparisons).
  [[nodiscard]] static FilterConfig none();

  bool operator==(const FilterConfig&) const = default;
};

// Optional per-step timing of apply() (benchmarks): nanoseconds of each step of the last
// apply(), 0 for a step that is off. kCopy is the copy of the input into the output frame.
struct FilterStageTimes {
  enum Step : int { kCopy, kBin, kMask, kTemporalVariance, kTemporalAverage, kMean, kBilateral, kStepCount };
  std::array<std::int64_t, kStepCount> ns{};
  static const char* name(int step);
};

class FilterChain {
 public:
  // For a camera of width x height pixels; the output is binned (output_width(), output_height()).
  // Throws std::invalid_argument when config.check() is not empty.
  FilterChain(const FilterConfig& config, int width, int height);

  // out = in filtered; in is not modified. out must already have the chain's output size (then
  // no allocation happens; otherwise it is resized, which allocates). Returns false, and leaves
  // out untouched, when in does not have the camera's size.
  // The temporal filters' history is dropped when the sequence number goes backwards or
  // jumps by more than their window (its content would be from another scene or too old).
  bool apply(const Frame& in, Frame& out);
  // Drops the temporal history (a new session).
  void reset();

  [[nodiscard]] const FilterConfig& config() const { return config_; }
  [[nodiscard]] int binning_factor() const { return factor_; }
  [[nodiscard]] int output_width() const { return out_width_; }
  [[nodiscard]] int output_height() const { return out_height_; }
  // Pixels invalidated in the last apply(): by the mask, by the temporal-variance filter.
  [[nodiscard]] std::size_t last_masked() const { return last_masked_; }
  [[nodiscard]] std::size_t last_flying_removed() const;
  // Benchmarks: when times is not null, apply() writes the time of each step there (a clock
  // read per step; nothing when null, the default). No allocation either way.
  void set_stage_times(FilterStageTimes* times) { times_ = times; }

 private:
  FilterConfig config_;
  int width_, height_;
  int factor_;
  int out_width_, out_height_;
  FrameBinner binner_;
  InvalidMaskFilter mask_;
  std::optional<TemporalVarianceFilter> variance_;
  std::optional<TemporalAverageFilter> average_;
  std::optional<MeanFilter> mean_;
  std::optional<BilateralFilter> bilateral_;
  std::uint64_t last_seq_ = 0;
  bool have_seq_ = false;
  std::size_t last_masked_ = 0;
  FilterStageTimes* times_ = nullptr;
};

}  // namespace respgate
