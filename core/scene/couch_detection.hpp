#pragma once
// Couch detection after the method's Algorithm 7:
//  1. normals by central differences n = (p[u+k,v]-p[u-k,v]) x (p[u,v+k]-p[u,v-k]) on a
//     box-smoothed copy of the points (raw ToF noise of ~1 cm would swamp 1-pixel differences),
//  2. a 2-D histogram of the normal's two angles, each pixel weighted by its amplitude,
//  3. the strongest peaks (local maxima); pixels in a peak's bin (and its 8 neighbours) are
//     flood-filled into 4-connected components in the image: parallel planes (couch, floor,
//     the nearly planar top of a torso, a box) share a bin but not a component,
//  4. a least-squares plane through each large component, refined on all points near it,
//  5. the choice: the lowest flat plane that has nothing large far above it. The floor beside
//     the couch can be the largest plane in view, but the couch and the patient lie a metre
//     above it; the top of a torso is flat too, but the couch lies below it. So the couch is
//     found with a patient already on it (a daemon restarted mid-session) as on an empty couch.
// Steps 1-3 run on a decimated grid of about 160 pixels across, so that the parameters (in
// pixels of that grid) and the cost do not depend on the camera's resolution; step 4 uses
// every pixel of the component's cells. Runs at session start (a few ms).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera/frame.hpp"
#include "core/geometry/plane_fit.hpp"
#include "core/geometry/point_cloud.hpp"

namespace respgate {

struct CouchDetectionParams {
  int smoothing_radius_px = 3;    // box filter half-size for the normals only
  int normal_step_px = 4;         // k in the central differences
  double max_depth_step_mm = 40;  // a difference larger than this is an edge, no normal there
  double bin_deg = 3.0;           // histogram bin width of each angle
  double max_angle_deg = 60.0;    // normals tilted more than this from the optical axis are ignored
  // The couch plane must be supported by at least this share of the image (its points within
  // the inlier tolerance, counted after refinement). Beside a patient the couch is seen as
  // narrow strips that noise breaks into pieces, so the share is a property of the plane,
  // not of one 4-connected piece of it.
  double min_share = 0.03;
  // A piece (4-connected component in a histogram peak) seeds a plane from this share of the
  // decimated grid on: small enough that a strip broken by noise still seeds, large enough
  // that a few pixels cannot.
  double min_seed_share = 0.004;
  double inlier_mm = 10.0;            // refinement keeps points within max(2.5 rms, this) of the plane
  int grid_width_px = 160;            // decimated grid width for steps 1-3
  double far_above_mm = 500.0;        // "far above" a candidate plane starts here ...
  double max_far_above_share = 0.03;  // ... and a plane with more valid points there is not the couch
  double max_rms_mm = 20.0;           // a couch candidate must be this flat (RMS of its inliers)

  bool operator==(const CouchDetectionParams&) const = default;
};

struct CouchDetection {
  PlaneFit fit;
  std::size_t component_pixels = 0;  // of the winning component, full-resolution pixels
  std::size_t support_pixels = 0;    // points on the refined plane (fit.count), full resolution
  std::size_t candidates = 0;        // planes considered
};

class CouchDetector {
 public:
  explicit CouchDetector(CouchDetectionParams params = {}) : params_(params) {}
  [[nodiscard]] std::optional<CouchDetection> detect(const PointCloud& cloud, const Frame& frame);
  [[nodiscard]] const CouchDetectionParams& params() const { return params_; }
  // The planes considered by the last detect(), for diagnostics: offset, rms, share far above.
  [[nodiscard]] std::string describe_candidates() const;
  // Pixels of the winning component (for diagnostics and tests); 1 = couch.
  [[nodiscard]] const std::vector<std::uint8_t>& couch_mask() const { return mask_; }

 private:
  static constexpr std::size_t kMaxPeaks = 4;
  static constexpr std::size_t kComponentsPerPeak = 6;
  static constexpr std::size_t kMaxCandidates = kMaxPeaks * kComponentsPerPeak;
  struct Candidate {
    PlaneFit fit;
    PlaneAccumulator acc;  // the component's points, to refine the winner again
    std::size_t component_pixels = 0;
    double far_above_share = 0.0;
  };

  // A connected component of one histogram peak's pixels (the decimated grid).
  struct Component {
    int label = -1;
    double weight = 0.0;   // amplitude sum
    std::size_t size = 0;  // grid pixels
  };
  using Components = std::array<Component, kComponentsPerPeak>;

  void decimate(const PointCloud& cloud, const Frame& frame);
  void smooth();
  void compute_bins();
  std::size_t find_peaks(std::array<int, kMaxPeaks>& peaks) const;
  // The peak's heaviest components (heaviest first; their count), labelled in label_.
  std::size_t heaviest_components(int peak, Components& best);
  // Flood fill from seed over the peak's pixels: the component's amplitude and size.
  Component fill_component(std::size_t seed, int label, int peak);
  [[nodiscard]] bool in_peak(std::size_t i, int peak) const;
  // The component's plane as a candidate, unless a better-supported piece of it is one.
  void add_candidate(const PointCloud& cloud, const Component& component, double min_support);
  // The lowest flat plane with nothing large far above it; nullptr if none.
  [[nodiscard]] const Candidate* choose_couch() const;
  std::optional<PlaneFit> refine(const PointCloud& cloud, PlaneAccumulator acc, bool write_mask);
  [[nodiscard]] double share_far_above(const PointCloud& cloud, const Plane& plane) const;

  CouchDetectionParams params_;
  int stride_ = 1;
  PointCloud grid_;  // decimated cloud
  std::vector<std::uint16_t> grid_amplitude_;
  std::vector<Eigen::Vector3f> smoothed_;
  std::vector<std::uint8_t> smoothed_valid_;
  std::vector<int> bin_;  // per pixel: histogram bin, -1 without a normal
  std::vector<double> histogram_;
  std::vector<int> label_;
  std::vector<std::uint32_t> queue_;
  std::vector<std::uint8_t> mask_;
  int bins_per_axis_ = 0;
  std::array<Candidate, kMaxCandidates> candidates_{};
  std::size_t candidate_count_ = 0;
};

}  // namespace respgate
