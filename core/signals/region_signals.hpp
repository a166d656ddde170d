#pragma once
// Per-region breathing signals of one frame.
//
//  - distance (DESIGN.md: "fit a plane to the region's points; the plane's distance to the
//    camera over time is the breathing curve"): the region's plane keeps its orientation for
//    the session (the couch normal: the body's surface moves along it), so only its offset is
//    fitted: the inverse-variance weighted mean of the points' displacements along the normal,
//    each against the point's own reference (its surface at zero displacement, see "Per-pixel
//    model"). Against a free least-squares plane through the points (the first version) this
//    removes the tilt's noise, the body's curvature (the torso is no plane: which points fall
//    in the region, e.g. flank points crossing min_height_mm, moved the old plane by tenths
//    of a mm) and the equal weighting of grazing flank points whose noise is ten times the
//    top's. Outliers (flying pixels the temporal-variance filter missed) are rejected against
//    a first estimate. Reported as the displacement from the session's first frame along the
//    couch normal (inhale positive, mm), and as the distance of the region's plane (the free
//    fit of the first frame, moved by the displacement) to the camera along the line of sight
//    through the region's fixed centre. In the first frames, until the points know their noise
//    (5 frames), the mean is unweighted (noisier). NaN when the region has no points.
//  - volume: the surface triangulated over neighbouring pixels, (u,v),(u+1,v),(u,v+1) and
//    (u+1,v+1),(u,v+1),(u+1,v); each triangle's area projected on the couch plane times its
//    mean height above the couch (ml). Triangles are clipped exactly at the region borders
//    (Sutherland-Hodgman of the triangle's projection on the couch plane against each region
//    rectangle; the height is linear over a triangle, so each clipped piece contributes its area
//    times its height at its centroid): the regions' volumes add up to the volume of their
//    union, independent of where the pixels fall. Only triangles that straddle a border are
//    clipped; the others go whole to the region holding them. The surface is the per-pixel
//    model's: each vertex is its reference point moved along its ray by the local displacement,
//    the inverse-variance weighted mean of the displacements of the (2R+1)^2 pixels around it
//    (R = volume_smoothing_px). A grazing flank pixel then moves with its better neighbours
//    instead of adding its own noise, and a missing vertex (dropout, removed flying pixel) or a
//    rejected one is filled, so holes do not take their triangles' volume away. The static
//    shape keeps its full resolution (the reference); only the change is smoothed, over about
//    35 mm at R = 4. Unknown (NaN) for the first 48 frames, while the per-pixel model learns
//    (its level settles within about 2.5 s on the phantom).
//  - quality: valid points (the points that made the displacement this frame), the RMS residual
//    of a free least-squares plane through the region's points (how planar the region is), and
//    the coverage: share of the region's rectangle in the couch plane covered by measured
//    triangles (three valid pixels).
// Overlapping regions (custom layouts) are each computed in full: a point or a triangle
// counts for every region holding it.
// Triangles across a depth discontinuity (an occluding edge) would otherwise bridge the hidden
// space behind the edge: their background vertices are moved along their rays to the
// foreground's distance, which puts the edge half-way between the pixels, its expected place.
//
// Per-pixel model (learned causally from the first frame after reset_reference(); only for the
// pixels near the regions):
//  - reference distance: the pixel's radial distance at zero displacement of its region: a
//    running mean (over about reference_frames frames) of its distance plus its region's
//    displacement along the ray. Each update moves the references by a share of their residual
//    to the region's displacement, and those residuals have a weighted sum of zero: the update
//    never moves the region's signal (it would otherwise high-pass the breathing), it refines
//    the per-pixel shape. A pixel rejected as an outlier 8 frames in a row learns its reference
//    again (it was flying when the reference was taken, or the surface there changed). A pixel
//    first seen later (it was invalid, or hidden) counts after 32 frames of learning.
//  - noise variance: from frame-to-frame differences of the residual (the breathing hardly
//    changes between frames, the noise does): the weight of a point is 1 / that variance.
//    Measured, so it holds what the ToF noise model says (sigma ~ 1 / amplitude, rising at
//    grazing angles) and what the depth filters did to each pixel; an amplitude^2 weight would
//    miss the latter.
//  - residual variance: a point whose residual exceeds outlier_sigmas of it is rejected.
// Membership of a point in a region: its reference point (not its current, noisy one) inside
// the region's box in the couch plane and higher than min_height_mm. Which points a region
// averages must not depend on their noise: a point taken only when its noise pushed it in
// biases the mean, and the reference learning turns such a bias into a drift.
//
// Smoothing: each region's displacement and volume pass a causal adaptive filter, x += k (y -
// x), with k the steady-state gain of a Kalman filter for a random walk in white noise; the
// walk's variance per frame and the noise's are estimated from the signal's own first and
// second differences (running means over 64 frames). k is bounded below by 1 / (1 + L), L =
// smoothing_max_lag_frames: the lag behind a ramp, (1 - k) / k frames, is at most L. So a
// signal that moves much between frames against its noise (fast or deep breathing) is hardly
// smoothed (measured lag 2-20 ms from 10 mm up), a slow or shallow one is smoothed up to L
// frames (75 ms at 20 Hz for L = 1.5): the position error the lag causes, slope x lag, stays
// small either way. A step beyond 4 sigma of the filter's expectation (cough, patient or couch
// motion) passes at once. L = 0: no smoothing.
//
// The parts, in the order compute() runs them (each with its unit test in tests/core/):
//  1. scan (scan_pixels): couch coordinates of the scanned pixels, the pixels near the regions,
//     membership by reference point, each point's displacement against its reference, and the
//     regions' sums;
//  2. displacement (estimate_displacements, core/signals/region_displacement.hpp): first estimate,
//     outliers, refined estimate;
//  3. per-pixel model (update_pixel_models, core/signals/pixel_model.hpp): outliers, relearning, the
//     reference's and variances' update, the weights of the displacement field;
//  4. volume (core/signals/displacement_field.hpp, place_model_vertices, core/signals/region_volume.hpp): the
//     field's window sums, the model vertices, the triangles with exact clipping;
//  5. smoothing (publish, core/signals/signal_smoother.hpp): the adaptive smoother, coverage, residual,
//     the plane's distance.
// Cost: about 1.3 ms per frame at 200x200 and 2.8 ms at 640x480 (binned 2x2 before the
// filters) on one core of the 2-core VM (README, "Processing time per stage"); it grows with
// the pixels near the regions (about 15,000 of the 40,000 at 200x200), so with the camera's
// resolution. The per-pixel work is kept in the order of operations of the first
// version (sums in the same order, the same float expressions): a change of speed must leave
// the replay CSVs byte-identical (tests/bench/check_replay_identical.sh).
// All buffers are sized on the first frame of a camera size; compute() then allocates nothing.
#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry/point_cloud.hpp"
#include "core/scene/body_geometry.hpp"
#include "core/signals/displacement_field.hpp"
#include "core/signals/pixel_model.hpp"
#include "core/signals/region_displacement.hpp"
#include "core/signals/region_volume.hpp"
#include "core/signals/signal_smoother.hpp"

namespace respgate {

struct RegionSignal {
  float displacement_mm = 0.0f;  // NaN without usable points
  float volume_ml = 0.0f;        // NaN while unknown (the first 48 frames)
  std::uint32_t valid_points = 0;
  float fit_residual_mm = 0.0f;
  float distance_mm = 0.0f;  // camera to region plane along the centre line of sight
  float coverage = 0.0f;     // 0..1: share of the region's couch-plane area under valid triangles
};

struct SignalParams {
  double min_height_mm = 10.0;     // surface points lower than this belong to the couch
  double discontinuity_mm = 30.0;  // radial step between neighbours that marks an edge
  int reference_frames = 32;       // per-pixel reference and noise: running means over about this many frames
  double outlier_sigmas = 4.0;     // a point this many of its residual sigmas off is rejected
  // The displacement field under the volume: weighted mean over (2R+1)^2 pixels (R = this);
  // 0: the measured surface (holes and outliers still take their model point).
  int volume_smoothing_px = 4;
  // Causal smoothing of each region's displacement and volume, adaptive, lagging by at most
  // this many frames (a ramp's lag; 1 frame = 50 ms at 20 Hz); 0: none. See "Smoothing".
  // 1.5 frames: the rigid object's 0.09 mm RMS falls to 0.045 mm (1 frame: 0.053 mm).
  double smoothing_max_lag_frames = 1.5;

  bool operator==(const SignalParams&) const = default;
};

// Pixel indices of one frame, sized once per camera size: each pixel at most once, so a push
// needs neither a capacity check nor an allocation.
struct PixelList {
  std::vector<std::uint32_t> index;
  std::size_t size = 0;
  void resize(std::size_t pixels) {
    index.resize(pixels);
    size = 0;
  }
  void clear() { size = 0; }
  void push(std::uint32_t i) { index[size++] = i; }
  [[nodiscard]] const std::uint32_t* begin() const { return index.data(); }
  [[nodiscard]] const std::uint32_t* end() const { return index.data() + size; }
};

class RegionSignalExtractor {
 public:
  explicit RegionSignalExtractor(SignalParams params = {}) : params_(params) {}
  // Computes signals for all regions of the geometry. The first call after reset_reference()
  // fixes each region's reference (displacement 0) and starts the per-pixel model.
  void compute(const PointCloud& cloud, const SessionGeometry& geometry, std::array<RegionSignal, kMaxRegions>& out);
  void reset_reference() { have_reference_ = false; }
  [[nodiscard]] const SignalParams& params() const { return params_; }

 private:
  // The frame's constants: the couch frame, the regions, the thresholds.
  struct FrameConstants {
    Eigen::Matrix3f rot;  // camera to couch coordinates: rot (p - origin)
    Eigen::Vector3f origin;
    Eigen::Vector3f up_cam;  // the couch normal in camera coordinates
    RegionBoxes layout;
    float min_height_mm = 0.0f;
    float edge_mm = 0.0f;
    PixelLearning learning;
  };
  // The frame's per-region sums and estimates.
  struct FrameSums {
    // Heights of the region's points above the couch (their sum and sum of squares, shifted by
    // the first point's height for conditioning): the fit residual and the plane's distance.
    std::array<double, kMaxRegions> h_shift{}, h_sum{}, h_sum2{};
    std::array<std::uint32_t, kMaxRegions> member_count{};
    // The points' displacements: all, and those within an edge step of the last displacement.
    std::array<DisplacementSums, kMaxRegions> all{}, near_last{};
    std::array<double, kMaxRegions> s{};            // the regions' displacements, before smoothing
    std::array<std::uint32_t, kMaxRegions> used{};  // the points they were made from
    PixelRect near_rect;                            // holds the pixels near the regions
  };

  // The named parts of compute(), in their order.
  void prepare(const PointCloud& cloud, const Eigen::Matrix3f& rot);
  void scan_pixels(const PointCloud& cloud, const FrameConstants& k, bool full_scan, FrameSums& sums);
  // Inlined into the scan (called for most pixels of every frame).
  [[gnu::always_inline]] inline void take_point(const PointCloud& cloud, const FrameConstants& k, std::size_t i,
                                                FrameSums& sums);
  void estimate_displacements(const PointCloud& cloud, const FrameConstants& k, bool first, FrameSums& sums);
  void update_pixel_models(const PointCloud& cloud, const FrameConstants& k, bool first, bool field,
                           const FrameSums& sums);
  static std::array<float, kMaxRegions + 1> followed_displacements_mm(const FrameSums& sums);
  void place_model_vertices(const FrameConstants& k, bool field, const FrameSums& sums);
  [[nodiscard]] VolumeSums accumulate_volumes(const PointCloud& cloud, const FrameConstants& k,
                                              const PixelRect& near_rect) const;
  void publish(const SessionGeometry& geometry, const FrameSums& sums, const VolumeSums& volume,
               std::array<RegionSignal, kMaxRegions>& out);
  double plane_distance_mm(const SessionGeometry& geometry, std::size_t r, const FrameSums& sums, double h_mean_mm,
                           double displacement_mm);

  SignalParams params_;
  // Per pixel, this frame:
  std::vector<Eigen::Vector3f> couch_points_;  // the mesh vertex, couch coordinates
  std::vector<std::int8_t> region_of_;         // region index or -1
  std::vector<float> delta_mm_;                // displacement along the couch normal
  std::vector<float> vertex_mm_;               // the mesh vertex's radial distance
  std::vector<std::uint8_t> status_;           // VertexStatus: which vertex
  DisplacementField field_;                    // under the volume
  int field_width_ = 0;
  PixelList members_;  // pixels in at least one region
  PixelList near_;     // pixels near the regions
  // Per pixel, learned:
  std::vector<PixelModel> model_;
  // The model's ray in couch coordinates, rot * ray (its reference point's direction from the
  // measured point): the scan's membership test needs it for every near pixel of every frame;
  // it changes only with the ray (a new model) or the couch frame (prepare()).
  std::vector<Eigen::Vector3f> couch_ray_;
  Eigen::Matrix3f model_rotation_ = Eigen::Matrix3f::Zero();  // the couch frame of the models' up shares
  std::array<AdaptiveSmoother, kMaxRegions> smooth_displacement_{}, smooth_volume_{};
  std::array<double, kMaxRegions> reference_distance_mm_{};  // NaN until a plane fit gave it
  std::array<double, kMaxRegions> last_raw_mm_{};            // the last displacement, before smoothing
  std::uint32_t frame_ = 0;                                  // frames since the reference
  PixelRect scan_;                                           // the image rectangle scanned (empty: the whole image)
  bool have_reference_ = false;
};

}  // namespace respgate
