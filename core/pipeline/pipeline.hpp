#pragma once
// The per-frame computation, from a depth frame to a gating decision:
//   frame -> points -> (session start: couch, patient, body axes, regions frozen)
//         -> per-region signals -> breathing analysis -> gate (core/gating/gate.hpp) -> FrameResult
// Until the session geometry is established every frame holds (no couch / no patient);
// the detection runs on those first frames only. After that, process() allocates nothing.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera/frame.hpp"
#include "core/camera/ray_table.hpp"
#include "core/filters/filter_chain.hpp"
#include "core/gating/gate.hpp"
#include "core/geometry/point_cloud.hpp"
#include "core/scene/body_geometry.hpp"
#include "core/scene/couch_detection.hpp"
#include "core/signals/breathing_analysis.hpp"
#include "core/signals/region_signals.hpp"
#include "core/tof/distance_calibration.hpp"

namespace respgate {

struct PipelineConfig {
  std::uint16_t min_amplitude = 40;  // pixels darker than this are invalid
  CouchDetectionParams couch;
  SegmentationParams segmentation;
  SignalParams signals;
  GateConfig gate;
  // The gating region by name, resolved against the session's regions when
  // the geometry is established (a name the layout lacks holds with no_patient). Empty: use
  // gate.region_index.
  std::string gate_region_name;
  // The surrogate chosen automatically: the region with the most breathing energy (the
  // breathing analysis' F_k). It changes only while the beam is held, and only to a region
  // with clearly more energy (auto_surrogate_margin times), and the gate learns again.
  bool auto_surrogate = false;
  double auto_surrogate_margin = 1.25;
  BreathingAnalysisParams analysis;
  double couch_check_share = 0.5;  // share of couch pixels that must still lie on the couch
  // Optional distance calibration, applied to every frame before the point cloud
  // (null: none). Must match the camera size: calibration_fits_camera(); the constructor
  // throws std::invalid_argument otherwise.
  std::shared_ptr<const DistanceCalibration> calibration;
  // Depth filters, applied after the calibration and before the point cloud,
  // to a preallocated working copy (the caller's frame is not modified). Defaults and why:
  // core/filters/filter_chain.hpp. The constructor throws std::invalid_argument when
  // filters.check() is not empty.
  FilterConfig filters;

  bool operator==(const PipelineConfig&) const = default;
};

// Everything the daemon publishes and records about one frame. Plain data, fixed size.
struct FrameResult {
  std::uint64_t seq = 0;
  std::int64_t capture_ns = 0;
  bool has_frame = false;  // false: a decision made because no frame arrived
  bool beam_enable = false;
  HoldMask hold_reasons = 0;
  int region_count = 0;
  std::array<RegionSignal, kMaxRegions> regions{};
  double gating_signal = 0.0;  // relative to the baseline
  double baseline = 0.0;
  double window_lower = 0.0, window_upper = 0.0;
  double breathing_rate_bpm = 0.0;
  double phase = 0.0;                 // breathing phase 0..1, 0 = end of inhale; NaN while unknown
  BreathingAnalysisResult breathing;  // per-region energy, alpha, type
  std::array<float, kMaxTruthChannels> truth{};
  int truth_count = 0;
  // The surrogate this decision used (it can change by command);
  // -1: not from the pipeline (a hold decided by the daemon).
  int gating_region_index = -1;
  GatingQuantity gating_quantity = GatingQuantity::kDisplacement;
  // The gate's qualification (GateOutput::qualified, cycle_completed): the publisher turns
  // them into GatingDecision.qualified_since_seq (core/gating/qualification.hpp).
  bool qualified = false;
  bool cycle_completed = false;
  // The gate's mode, and in breath-hold mode its state and the coaching values (window_lower,
  // window_upper are then the breath-hold band, gating_signal the level relative to the baseline).
  GateMode gate_mode = GateMode::kAmplitude;
  BreathHoldOutput breath_hold;
  std::uint32_t breath_holds = 0;  // holds counted (settled) since the gate last reset
  double last_hold_s = 0.0;        // duration of the last counted hold that has ended
  double total_hold_s = 0.0;       // durations of all counted holds that have ended
};

// Optional per-stage timing of process() for benchmarks (Pipeline::
// set_stage_times): nanoseconds of each stage of the last process(), 0 for a stage not
// reached (a camera fault, a frame before the session geometry) or off (no calibration). On
// the frame that establishes the geometry, kCouchCheck includes the detection.
struct PipelineStageTimes {
  enum Stage : int { kCalibration, kFilters, kPointCloud, kCouchCheck, kRegions, kAnalysis, kGate, kStageCount };
  std::array<std::int64_t, kStageCount> ns{};
  FilterStageTimes filters;  // the filters stage, per filter
};

// Whether config.calibration (if any) is for the camera's image size. False with error naming
// both sizes, e.g. "the distance calibration is for 100x100 pixels, the camera has 64x48". The
// Pipeline constructor requires it; callers check it first with this function.
[[nodiscard]] bool calibration_fits_camera(const PipelineConfig& config, const CameraIntrinsics& camera,
                                           std::string& error);

class Pipeline {
 public:
  Pipeline(const CameraIntrinsics& intrinsics, const PipelineConfig& config);

  // One frame. upstream: reasons the caller already knows (e.g. a frame gap it counted).
  void process(const Frame& frame, bool armed, HoldMask upstream, FrameResult& out);
  // No frame arrived in time: a decision that holds, keeping the last signals.
  void process_missing_frame(std::int64_t now_ns, bool armed, HoldMask reasons, FrameResult& out);

  // Operator commands, applied between frames (never during process()).
  // Each returns false and changes nothing when the values are invalid; none allocates.
  // See Gate::set_amplitude_window / set_phase_window.
  bool set_amplitude_window(double lower, double upper);
  bool set_phase_window(double lower, double upper);
  // The gating region (index into the session's regions, the layout's order) and quantity;
  // the gate learns the new surrogate's cycles from scratch. Also before the session geometry
  // is established (the index then replaces gate_region_name).
  bool set_surrogate(int region_index, GatingQuantity quantity);
  void reset_baseline();
  // Breath-hold gating: the band (Gate::set_breath_hold_band), or a reference hold that sets it
  // within [min_lower, max_upper] (Gate::request_breath_hold_reference).
  bool set_breath_hold_window(double lower, double upper);
  bool request_breath_hold_reference(double min_lower, double max_upper);
  [[nodiscard]] bool breath_hold_reference_pending() const { return gate_.breath_hold().reference_pending(); }
  // After any of the six above, the next decision that is armed when the one before was not
  // starts the gate's learning anew (cycles, baseline): a changed gate enables only after it
  // has seen regular breathing on its new parameters since it was armed.
  [[nodiscard]] bool relearn_on_arm() const { return relearn_on_arm_; }
  // A stall longer than the frame timeout (the caller detects it): the gate re-qualifies
  // (Gate::requalify). Allocation-free.
  void requalify() { gate_.requalify(); }
  [[nodiscard]] const GateConfig& gate_config() const { return gate_.config(); }
  [[nodiscard]] int gating_region_index() const { return gate_region_index_; }

  [[nodiscard]] const std::optional<SessionGeometry>& geometry() const { return geometry_; }
  // The frame the newest process() built its points from (calibrated, binned and filtered):
  // the session's couch was detected on such a frame, so the couch re-check looks at one too
  // (with processing_intrinsics()).
  [[nodiscard]] const Frame& filtered_frame() const { return filtered_; }
  [[nodiscard]] std::vector<std::string> region_names() const;
  [[nodiscard]] const PipelineConfig& config() const { return config_; }
  [[nodiscard]] const RayTable& rays() const { return rays_; }
  // The camera model of the frames after binning (filtered_frame(), rays()): the camera's own
  // when the filters do not bin.
  [[nodiscard]] const CameraIntrinsics& processing_intrinsics() const { return processing_camera_; }
  // Benchmarks: when not null, process() writes its stage times there (a clock
  // read per stage); null (the default) costs nothing. No allocation either way.
  void set_stage_times(PipelineStageTimes* times);

 private:
  bool establish_geometry(const Frame& frame, HoldMask& reasons);
  [[nodiscard]] bool couch_still_there() const;
  void decide(std::int64_t t_ns, bool armed, HoldMask reasons, FrameResult& out);
  const Frame& calibrated(const Frame& frame);  // frame itself when no calibration

  PipelineConfig config_;
  CameraIntrinsics camera_;             // of the frames process() takes
  CameraIntrinsics processing_camera_;  // of the image after binning, which the stages after it see
  RayTable rays_;
  PointCloud cloud_;
  CouchDetector couch_detector_;
  BodySegmenter segmenter_;
  RegionSignalExtractor extractor_;
  Gate gate_;
  bool last_beam_enable_ = false;
  bool relearn_on_arm_ = false;  // a parameter changed since the gate was last armed
  bool was_armed_ = false;       // the previous decision's arming
  void choose_surrogate_automatically();
  BreathingAnalyzer analysis_;
  int gate_region_index_ = 0;  // resolved from the name at session start
  std::optional<SessionGeometry> geometry_;
  std::vector<std::uint32_t> couch_pixels_;  // for the per-frame plausibility check
  double couch_tolerance_mm_ = 0.0;
  std::array<RegionSignal, kMaxRegions> last_regions_{};
  std::uint64_t last_seq_ = 0;
  bool have_seq_ = false;
  Frame calibrated_;  // sized at construction when a calibration is set
  FilterChain filters_;
  Frame filtered_;  // the working copy, sized at construction
  PipelineStageTimes* stage_times_ = nullptr;
};

}  // namespace respgate
