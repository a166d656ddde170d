#include "core/pipeline.hpp"

#include <cmath>

namespace respgate {

Pipeline::Pipeline(const CameraIntrinsics& intrinsics, const PipelineConfig& config)
    : config_(config),
      rays_(intrinsics),
      couch_detector_(config.couch),
      segmenter_(config.segmentation),
      extractor_(config.signals),
      rate_(config.rate_min_hysteresis),
      gate_(config.gate) {
  cloud_.resize(intrinsics.width, intrinsics.height);
  couch_pixels_.reserve(cloud_.points.size());
}

std::vector<std::string> Pipeline::region_names() const {
  std::vector<std::string> names;
  if (geometry_)
    for (int r = 0; r < geometry_->region_count; ++r) names.push_back(geometry_->regions[static_cast<std::size_t>(r)].name_str());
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
  if (config_.gate.region_index >= g.region_count) {
    reasons |= kHoldNoPatient;
    return false;
  }
  couch_pixels_.clear();
  const auto& mask = couch_detector_.couch_mask();
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) couch_pixels_.push_back(static_cast<std::uint32_t>(i));
  couch_tolerance_mm_ = std::max(4.0 * couch->fit.rms_mm, config_.couch.inlier_mm);
  geometry_ = g;
  extractor_.reset_reference();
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

  if (frame.width != rays_.width() || frame.height != rays_.height() || frame.depth.size() != frame.pixel_count() ||
      frame.amplitude.size() != frame.pixel_count()) {
    reasons |= kHoldCameraFault;
    out.region_count = 0;
    decide(frame.capture_ns, armed, reasons, out);
    return;
  }
  cloud_.fill(frame, rays_, config_.min_amplitude);

  if (!geometry_ && !establish_geometry(frame, reasons)) {
    out.region_count = 0;
    decide(frame.capture_ns, armed, reasons, out);
    return;
  }
  if (!couch_still_there()) reasons |= kHoldNoCouch;
  extractor_.compute(cloud_, *geometry_, out.regions);
  out.region_count = geometry_->region_count;
  last_regions_ = out.regions;
  decide(frame.capture_ns, armed, reasons, out);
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

void Pipeline::decide(std::int64_t t_ns, bool armed, HoldMask reasons, FrameResult& out) {
  GateInput in;
  in.t_ns = t_ns;
  in.armed = armed;
  in.upstream = reasons;
  const auto r = static_cast<std::size_t>(config_.gate.region_index);
  if (out.has_frame && out.region_count > config_.gate.region_index) {
    const RegionSignal& s = out.regions[r];
    in.signal = config_.gate.quantity == GatingQuantity::kDisplacement ? s.displacement_mm : s.volume_ml;
    in.region_points = s.valid_points;
  } else {
    in.signal = std::nan("");
  }
  const GateOutput g = gate_.update(in);
  if (out.has_frame && std::isfinite(in.signal)) rate_.update(t_ns, in.signal);
  out.beam_enable = g.beam_enable;
  out.hold_reasons = g.hold_reasons;
  out.gating_signal = g.relative_signal;
  out.baseline = g.baseline;
  out.window_lower = config_.gate.window_lower;
  out.window_upper = config_.gate.window_upper;
  out.breathing_rate_bpm = rate_.rate_bpm();
}

}  // namespace respgate
