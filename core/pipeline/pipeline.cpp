#include "core/pipeline/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace respgate {

namespace {
// Laps of the optional stage timing: nothing when times is null.
class StageClock {
 public:
  explicit StageClock(PipelineStageTimes* times) : times_(times) {
    if (times_) times_->ns.fill(0), last_ = std::chrono::steady_clock::now();
  }
  void lap(int stage) {
    if (!times_) return;
    const auto now = std::chrono::steady_clock::now();
    times_->ns[static_cast<std::size_t>(stage)] =
        std::chrono::duration_cast<std::chrono::nanoseconds>(now - last_).count();
    last_ = now;
  }

 private:
  PipelineStageTimes* times_;
  std::chrono::steady_clock::time_point last_{};
};
}  // namespace

void Pipeline::set_stage_times(PipelineStageTimes* times) {
  stage_times_ = times;
  filters_.set_stage_times(times ? &times->filters : nullptr);
}

bool calibration_fits_camera(const PipelineConfig& config, const CameraIntrinsics& camera, std::string& error) {
  const DistanceCalibration* calibration = config.calibration.get();
  if (calibration == nullptr || (calibration->width() == camera.width && calibration->height() == camera.height))
    return true;
  error = "the distance calibration is for " + std::to_string(calibration->width()) + "x" +
          std::to_string(calibration->height()) + " pixels, the camera has " + std::to_string(camera.width) + "x" +
          std::to_string(camera.height);
  return false;
}

namespace {
// The constructor's precondition, checked before any member is built from the configuration.
const PipelineConfig& fitting_camera(const PipelineConfig& config, const CameraIntrinsics& camera) {
  if (std::string error; !calibration_fits_camera(config, camera, error))
    throw std::invalid_argument("Pipeline: " + error);
  return config;
}
}  // namespace

Pipeline::Pipeline(const CameraIntrinsics& intrinsics, const PipelineConfig& config)
    : config_(fitting_camera(config, intrinsics)),
      camera_(intrinsics),
      processing_camera_(
          binned_intrinsics(intrinsics, binning_factor(config.filters.binning, intrinsics.width, intrinsics.height))),
      rays_(processing_camera_),
      couch_detector_(config.couch),
      segmenter_(config.segmentation),
      extractor_(config.signals),
      gate_(config.gate),
      analysis_(config.analysis),
      filters_(config.filters, intrinsics.width, intrinsics.height) {
  filtered_.resize(processing_camera_.width, processing_camera_.height);
  cloud_.resize(processing_camera_.width, processing_camera_.height);
  couch_pixels_.reserve(cloud_.points.size());
  if (config_.calibration) calibrated_.resize(intrinsics.width, intrinsics.height);
}

// The distance calibration stage: a corrected copy in a preallocated frame.
const Frame& Pipeline::calibrated(const Frame& frame) {
  if (!config_.calibration) return frame;
  std::copy(frame.depth.begin(), frame.depth.end(), calibrated_.depth.begin());
  std::copy(frame.amplitude.begin(), frame.amplitude.end(), calibrated_.amplitude.begin());
  calibrated_.seq = frame.seq;
  calibrated_.capture_ns = frame.capture_ns;
  calibrated_.depth_unit_mm = frame.depth_unit_mm;
  config_.calibration->apply(calibrated_);
  return calibrated_;
}

std::vector<std::string> Pipeline::region_names() const {
  std::vector<std::string> names;
  if (geometry_)
    for (int r = 0; r < geometry_->region_count; ++r)
      names.push_back(geometry_->regions[static_cast<std::size_t>(r)].name_str());
  return names;
}

bool Pipeline::establish_geometry(const Frame& frame, HoldMask& reasons) {
  const auto couch = couch_detector_.detect(cloud_, frame);
  if (!couch) {
    reasons |= kHoldNoCouch | kHoldNoPatient;
    return false;
  }
  SessionGeometry g;
  if (segmenter_.establish(cloud_, couch->fit.plane, g) != SegmentationResult::kOk) {
    reasons |= kHoldNoPatient;
    return false;
  }
  // The gating region by name against this session's regions.
  const int gate_region =
      config_.gate_region_name.empty() ? config_.gate.region_index : g.region_index(config_.gate_region_name.c_str());
  if (gate_region < 0 || gate_region >= g.region_count) {
    reasons |= kHoldNoPatient;
    return false;
  }
  gate_region_index_ = gate_region;
  couch_pixels_.clear();
  const auto& mask = couch_detector_.couch_mask();
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) couch_pixels_.push_back(static_cast<std::uint32_t>(i));
  couch_tolerance_mm_ = std::max(4.0 * couch->fit.rms_mm, config_.couch.inlier_mm);
  geometry_ = g;
  extractor_.reset_reference();
  analysis_.configure(g);
  return true;
}

bool Pipeline::couch_still_there() const {
  // The couch pixels found at session start must still see the couch plane: a moved couch,
  // a blocked view or a garbage frame fails this.
  std::size_t on = 0, seen = 0;
  for (const std::uint32_t i : couch_pixels_) {
    if (!cloud_.valid[i]) continue;
    ++seen;
    if (std::abs(geometry_->couch.signed_distance(cloud_.points[i])) <= couch_tolerance_mm_) ++on;
  }
  return seen > 0 && static_cast<double>(on) >= config_.couch_check_share * static_cast<double>(couch_pixels_.size());
}

void Pipeline::process(const Frame& frame, bool armed, HoldMask upstream, FrameResult& out) {
  out.seq = frame.seq;
  out.capture_ns = frame.capture_ns;
  out.has_frame = true;
  out.truth = frame.truth;
  out.truth_count = frame.truth_count;
  HoldMask reasons = upstream;
  if (have_seq_ && frame.seq != last_seq_ + 1) reasons |= kHoldFrameGap;
  last_seq_ = frame.seq;
  have_seq_ = true;

  if (frame.width != camera_.width || frame.height != camera_.height || frame.depth.size() != frame.pixel_count() ||
      frame.amplitude.size() != frame.pixel_count()) {
    reasons |= kHoldCameraFault;
    out.region_count = 0;
    decide(frame.capture_ns, armed, reasons, out);
    return;
  }
  StageClock clock(stage_times_);
  const Frame& corrected = calibrated(frame);
  if (config_.calibration) clock.lap(PipelineStageTimes::kCalibration);
  filters_.apply(corrected, filtered_);  // sizes checked above
  clock.lap(PipelineStageTimes::kFilters);
  cloud_.fill(filtered_, rays_, config_.min_amplitude);
  clock.lap(PipelineStageTimes::kPointCloud);

  if (!geometry_ && !establish_geometry(filtered_, reasons)) {
    out.region_count = 0;
    decide(frame.capture_ns, armed, reasons, out);
    return;
  }
  if (!couch_still_there()) reasons |= kHoldNoCouch;
  clock.lap(PipelineStageTimes::kCouchCheck);
  extractor_.compute(cloud_, *geometry_, out.regions);
  clock.lap(PipelineStageTimes::kRegions);
  analysis_.update(frame.capture_ns, out.regions);
  clock.lap(PipelineStageTimes::kAnalysis);
  out.region_count = geometry_->region_count;
  last_regions_ = out.regions;
  decide(frame.capture_ns, armed, reasons, out);
  clock.lap(PipelineStageTimes::kGate);
}

void Pipeline::process_missing_frame(std::int64_t now_ns, bool armed, HoldMask reasons, FrameResult& out) {
  out.seq = last_seq_;
  out.capture_ns = 0;
  out.has_frame = false;
  out.truth_count = 0;
  out.region_count = geometry_ ? geometry_->region_count : 0;
  out.regions = last_regions_;
  decide(now_ns, armed, reasons | kHoldNoFreshFrame, out);
}

// Operator commands. config_.gate follows the gate's own configuration.
bool Pipeline::set_amplitude_window(double lower, double upper) {
  if (!gate_.set_amplitude_window(lower, upper)) return false;
  config_.gate = gate_.config();
  relearn_on_arm_ = true;
  return true;
}

bool Pipeline::set_phase_window(double lower, double upper) {
  if (!gate_.set_phase_window(lower, upper)) return false;
  config_.gate = gate_.config();
  relearn_on_arm_ = true;
  return true;
}

bool Pipeline::set_surrogate(int region_index, GatingQuantity quantity) {
  const int count = geometry_ ? geometry_->region_count : kMaxRegions;
  if (region_index < 0 || region_index >= count) return false;
  if (!gate_.set_surrogate(region_index, quantity)) return false;
  config_.gate = gate_.config();
  config_.gate_region_name.clear();  // the index rules from now on (clear() keeps the buffer)
  gate_region_index_ = region_index;
  relearn_on_arm_ = true;
  return true;
}

void Pipeline::reset_baseline() {
  gate_.reset_baseline();
  relearn_on_arm_ = true;
}

bool Pipeline::set_breath_hold_window(double lower, double upper) {
  if (!gate_.set_breath_hold_band(lower, upper)) return false;
  config_.gate = gate_.config();
  relearn_on_arm_ = true;
  return true;
}

bool Pipeline::request_breath_hold_reference(double min_lower, double max_upper) {
  if (!std::isfinite(min_lower) || !std::isfinite(max_upper) || !(min_lower < max_upper)) return false;
  gate_.request_breath_hold_reference(BreathHoldBandBounds{min_lower, max_upper, max_upper - min_lower});
  config_.gate = gate_.config();
  relearn_on_arm_ = true;
  return true;
}

void Pipeline::choose_surrogate_automatically() {
  if (!config_.auto_surrogate || !geometry_ || last_beam_enable_) return;  // never under an enabled beam
  const BreathingAnalysisResult& a = analysis_.result();
  int best = -1;
  for (int k = 0; k < geometry_->region_count; ++k)
    if (best < 0 || a.energy_mm2[static_cast<std::size_t>(k)] > a.energy_mm2[static_cast<std::size_t>(best)]) best = k;
  if (best < 0 || best == gate_region_index_ || !(a.energy_mm2[static_cast<std::size_t>(best)] > 0.0f)) return;
  const float current = gate_region_index_ >= 0 ? a.energy_mm2[static_cast<std::size_t>(gate_region_index_)] : 0.0f;
  if (a.energy_mm2[static_cast<std::size_t>(best)] <= config_.auto_surrogate_margin * current) return;
  gate_region_index_ = best;
  config_.gate.region_index = best;
  gate_.reset();  // a new surrogate learns its own cycles
}

void Pipeline::decide(std::int64_t t_ns, bool armed, HoldMask reasons, FrameResult& out) {
  choose_surrogate_automatically();
  GateInput in;
  in.t_ns = t_ns;
  in.armed = armed;
  in.upstream = reasons;
  // Parameters changed while disarmed: the gate learns its cycles and baseline anew from the
  // moment it is armed again, on the new parameters (reset() does not allocate).
  if (armed && !was_armed_ && relearn_on_arm_) {
    gate_.reset();
    relearn_on_arm_ = false;
  }
  was_armed_ = armed;
  out.breathing = analysis_.result();  // the last one when no frame came
  const auto r = static_cast<std::size_t>(gate_region_index_);
  if (out.has_frame && out.region_count > gate_region_index_) {
    const RegionSignal& s = out.regions[r];
    in.signal = config_.gate.quantity == GatingQuantity::kDisplacement ? s.displacement_mm : s.volume_ml;
    in.region_points = s.valid_points;
  } else {
    in.signal = std::nan("");
  }
  const GateOutput g = gate_.update(in);
  last_beam_enable_ = g.beam_enable;
  out.beam_enable = g.beam_enable;
  out.hold_reasons = g.hold_reasons;
  out.gating_signal = g.relative_signal;
  out.baseline = g.baseline;
  const GateConfig& gate = gate_.config();  // a reference hold may have set the breath-hold band
  const bool breath_hold = gate.mode == GateMode::kBreathHold;
  out.window_lower = breath_hold ? gate.breath_hold.lower : config_.gate.window_lower;
  out.window_upper = breath_hold ? gate.breath_hold.upper : config_.gate.window_upper;
  out.gate_mode = gate.mode;
  out.breath_hold = g.breath_hold;
  out.breath_holds = gate_.breath_hold().holds();
  out.last_hold_s = gate_.breath_hold().last_hold_s();
  out.total_hold_s = gate_.breath_hold().total_hold_s();
  // Before the geometry, a region still known only by name is unresolved (-1).
  out.gating_region_index =
      geometry_ || config_.gate_region_name.empty() ? (geometry_ ? gate_region_index_ : config_.gate.region_index) : -1;
  out.gating_quantity = config_.gate.quantity;
  out.breathing_rate_bpm = g.rate_bpm;
  out.phase = g.phase;
  out.qualified = g.qualified;
  out.cycle_completed = g.cycle_completed;
}

}  // namespace respgate
