#include "core/filters/filter_chain.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace respgate {

namespace {
bool positive(double v) { return std::isfinite(v) && v > 0.0; }

// Laps of the optional step timing: one clock read per step when timing, nothing otherwise.
class StepClock {
 public:
  explicit StepClock(FilterStageTimes* times) : times_(times) {
    if (times_) times_->ns.fill(0), last_ = std::chrono::steady_clock::now();
  }
  void lap(int step) {
    if (!times_) return;
    const auto now = std::chrono::steady_clock::now();
    times_->ns[static_cast<std::size_t>(step)] =
        std::chrono::duration_cast<std::chrono::nanoseconds>(now - last_).count();
    last_ = now;
  }

 private:
  FilterStageTimes* times_;
  std::chrono::steady_clock::time_point last_{};
};
}  // namespace

const char* FilterStageTimes::name(int step) {
  static constexpr const char* kNames[kStepCount] = {
      "copy", "bin", "mask", "temporal_variance", "temporal_average", "mean", "bilateral"};
  return step >= 0 && step < kStepCount ? kNames[step] : "?";
}

std::string FilterConfig::check() const {
  if (binning.factor != BinningParams::kAuto && (binning.factor < 1 || binning.factor > BinningParams::kMaxFactor))
    return "binning: factor must be auto (0) or in [1, " + std::to_string(BinningParams::kMaxFactor) + "]";
  if (!(std::isfinite(binning.edge_mm) && binning.edge_mm >= 0.0)) return "binning: edge_mm must be >= 0";
  if (!(std::isfinite(mask.min_depth_mm) && std::isfinite(mask.max_depth_mm) && mask.min_depth_mm >= 0.0 &&
        mask.min_depth_mm < mask.max_depth_mm))
    return "mask: min_depth_mm must be >= 0 and below max_depth_mm";
  if (mask.saturation_amplitude <= mask.min_amplitude) return "mask: saturation_amplitude must exceed min_amplitude";
  const auto& tv = temporal_variance;
  if (tv.frames < 2 || tv.frames > TemporalVarianceParams::kMaxFrames)
    return "temporal variance: frames must be in [2, " + std::to_string(TemporalVarianceParams::kMaxFrames) + "]";
  if (tv.min_samples < 2 || tv.min_samples > tv.frames) return "temporal variance: min_samples must be in [2, frames]";
  if (!positive(tv.relative_threshold) || !positive(tv.absolute_threshold_mm2))
    return "temporal variance: thresholds must be positive";
  if (!positive(tv.noise.sigma_mm_at_ref) || !positive(tv.noise.ref_amplitude))
    return "temporal variance: the noise model must be positive";
  const auto& ta = temporal_average;
  if (ta.frames < 1 || ta.frames > TemporalAverageParams::kMaxFrames)
    return "temporal average: frames must be in [1, " + std::to_string(TemporalAverageParams::kMaxFrames) + "]";
  if (!(std::isfinite(ta.reset_mm) && ta.reset_mm >= 0.0)) return "temporal average: reset_mm must be >= 0";
  if (mean.radius < 1 || mean.radius > MeanFilterParams::kMaxRadius)
    return "mean: radius must be in [1, " + std::to_string(MeanFilterParams::kMaxRadius) + "]";
  if (!(std::isfinite(mean.edge_mm) && mean.edge_mm >= 0.0)) return "mean: edge_mm must be >= 0";
  if (bilateral.radius < 1 || bilateral.radius > BilateralParams::kMaxRadius)
    return "bilateral: radius must be in [1, " + std::to_string(BilateralParams::kMaxRadius) + "]";
  if (!positive(bilateral.sigma_spatial_px) || !positive(bilateral.sigma_range_mm))
    return "bilateral: sigmas must be positive";
  return {};
}

FilterConfig FilterConfig::none() {
  FilterConfig c;
  c.mask.enabled = false;
  c.temporal_variance.enabled = false;
  c.temporal_average.enabled = false;
  c.mean.enabled = false;
  c.bilateral.enabled = false;
  return c;
}

namespace {
const FilterConfig& checked(const FilterConfig& c) {
  if (std::string why = c.check(); !why.empty()) throw std::invalid_argument("filter configuration: " + why);
  return c;
}
}  // namespace

FilterChain::FilterChain(const FilterConfig& config, int width, int height)
    : config_(checked(config)),
      width_(width),
      height_(height),
      factor_(respgate::binning_factor(config.binning, width, height)),
      out_width_(width / factor_),
      out_height_(height / factor_),
      binner_(factor_, config.binning.edge_mm, config.mask),
      mask_(config.mask) {
  // Buffers only for the filters that run, at the binned size.
  const int w = out_width_, h = out_height_;
  if (config_.temporal_variance.enabled) variance_.emplace(config_.temporal_variance, w, h);
  if (config_.temporal_average.enabled) average_.emplace(config_.temporal_average, w, h);
  if (config_.mean.enabled) mean_.emplace(config_.mean, w, h);
  if (config_.bilateral.enabled) bilateral_.emplace(config_.bilateral, w, h);
}

void FilterChain::reset() {
  if (variance_) variance_->reset();
  if (average_) average_->reset();
  have_seq_ = false;
}

std::size_t FilterChain::last_flying_removed() const { return variance_ ? variance_->last_removed() : 0; }

bool FilterChain::apply(const Frame& in, Frame& out) {
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  if (in.width != width_ || in.height != height_ || in.depth.size() != n || in.amplitude.size() != n) return false;
  const auto out_n = static_cast<std::size_t>(out_width_) * static_cast<std::size_t>(out_height_);
  if (out.width != out_width_ || out.height != out_height_ || out.depth.size() != out_n ||
      out.amplitude.size() != out_n)
    out.resize(out_width_, out_height_);
  StepClock clock(times_);
  if (factor_ > 1) {
    last_masked_ = binner_.apply(in, out);  // the mask's rule applied within
    clock.lap(FilterStageTimes::kBin);
  } else {
    out.seq = in.seq;
    out.capture_ns = in.capture_ns;
    out.depth_unit_mm = in.depth_unit_mm;
    out.truth = in.truth;
    out.truth_count = in.truth_count;
    std::copy(in.depth.begin(), in.depth.end(), out.depth.begin());
    std::copy(in.amplitude.begin(), in.amplitude.end(), out.amplitude.begin());
    clock.lap(FilterStageTimes::kCopy);
    last_masked_ = config_.mask.enabled ? mask_.apply(out) : 0;
    if (config_.mask.enabled) clock.lap(FilterStageTimes::kMask);
  }

  if (have_seq_) {
    const int window =
        std::max(variance_ ? config_.temporal_variance.frames : 0, average_ ? config_.temporal_average.frames : 0);
    if (in.seq <= last_seq_ || in.seq - last_seq_ > static_cast<std::uint64_t>(window)) reset();
  }
  last_seq_ = in.seq;
  have_seq_ = true;

  if (variance_) variance_->apply(out), clock.lap(FilterStageTimes::kTemporalVariance);
  if (average_) average_->apply(out), clock.lap(FilterStageTimes::kTemporalAverage);
  if (mean_) mean_->apply(out), clock.lap(FilterStageTimes::kMean);
  if (bilateral_) bilateral_->apply(out), clock.lap(FilterStageTimes::kBilateral);
  return true;
}

}  // namespace respgate
