#include "core/signals/region_signals.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace respgate {

namespace {

// A pixel first seen after the reference frame joins the estimate after learning this long.
constexpr int kJoinFrames = 32;
// Pixels this far outside the union of the regions (couch plane) matter for no signal: no
// model, no triangles. Far more than a pixel's footprint, so that no triangle reaching into a
// region is lost.
constexpr float kNearMargin_mm = 50.0f;
constexpr std::uint32_t kVolumeLearningFrames = 48;
// The image rectangle scanned: the last frame's near pixels and this margin (pixels).
constexpr int kScanMargin = 8;
constexpr std::uint32_t kFullScanFrames = 64;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

void RegionSignalExtractor::prepare(const PointCloud& cloud, const Eigen::Matrix3f& rot) {
  const std::size_t n = cloud.points.size();
  if (model_.size() != n || field_width_ != cloud.width) {  // a new camera size: sized once, here
    couch_points_.resize(n);
    couch_ray_.resize(n);
    region_of_.resize(n);
    delta_mm_.resize(n);
    vertex_mm_.resize(n);
    status_.resize(n);
    field_.resize(cloud.width, cloud.height);
    field_width_ = cloud.width;
    model_.resize(n);
    members_.resize(n);
    near_.resize(n);
    have_reference_ = false;
  }
  if (!have_reference_) {
    std::fill(model_.begin(), model_.end(), PixelModel{});
    frame_ = 0;
    reference_distance_mm_.fill(kNaN);
    last_raw_mm_.fill(0.0);
    smooth_displacement_.fill(AdaptiveSmoother{});
    smooth_volume_.fill(AdaptiveSmoother{});
  } else if (rot != model_rotation_) {
    // The couch frame changed without a new reference: the rays' shares along the normal and
    // their couch-frame directions too.
    const Eigen::Vector3f up_cam = rot.row(2).transpose();
    for (std::size_t i = 0; i < n; ++i) {
      PixelModel& m = model_[i];
      if (m.count == 0) continue;
      m.up = -up_cam.dot(m.ray());
      couch_ray_[i] = rot * m.ray();
    }
  }
  model_rotation_ = rot;
}

void RegionSignalExtractor::take_point(const PointCloud& cloud, const FrameConstants& k, std::size_t i,
                                       FrameSums& sums) {
  // Membership by the pixel's reference point (its surface at zero displacement), not by its
  // current, noisy point: which points a region averages must not depend on their noise (a
  // point taken only when its noise pushed it in would bias the mean, and the reference
  // learning would turn that bias into a drift).
  const PixelModel& m = model_[i];
  Eigen::Vector3f q = couch_points_[i];
  float delta = 0.0f;
  if (m.count > 0) {
    const float step = m.ref_mm - cloud.distance_mm[i];  // along the ray, to the reference point
    delta = step * m.up;
    q += step * couch_ray_[i];
  }
  delta_mm_[i] = delta;
  if (q.z() < k.min_height_mm) return;  // the couch
  const bool estimates = m.count > 0 && m.in_estimate;
  const float wt = estimates ? weight_of(m) : 0.0f;
  for (std::size_t r = 0; r < k.layout.count; ++r) {
    if (!(*k.layout.exact)[r].contains(q.x(), q.y())) continue;
    if (region_of_[i] < 0) {
      region_of_[i] = static_cast<std::int8_t>(r);
      members_.push(static_cast<std::uint32_t>(i));
    }
    // Heights shifted by the region's first point's height, for conditioning.
    if (sums.member_count[r] == 0) sums.h_shift[r] = couch_points_[i].z();
    const double hz = couch_points_[i].z() - sums.h_shift[r];
    sums.h_sum[r] += hz;
    sums.h_sum2[r] += hz * hz;
    ++sums.member_count[r];
    if (estimates) {
      sums.all[r].add(wt, delta);
      if (std::abs(delta - static_cast<float>(last_raw_mm_[r])) <= k.edge_mm) sums.near_last[r].add(wt, delta);
    }
    if (k.layout.disjoint) break;
  }
}

void RegionSignalExtractor::scan_pixels(const PointCloud& cloud, const FrameConstants& k, bool full_scan,
                                        FrameSums& sums) {
  const int w = cloud.width, h = cloud.height;
  members_.clear();
  near_.clear();
  sums.near_rect = PixelRect{h, -1, w, -1};
  // The pixels near the regions stay where they are in the image (the regions are fixed in
  // couch coordinates): only the last frame's near rectangle and a margin are scanned, the
  // whole image at the first frame and every kFullScanFrames.
  if (full_scan || scan_.empty()) scan_ = PixelRect{0, h - 1, 0, w - 1};
  const FloatBox& u = k.layout.union_box;
  const float near_x0 = u.x0 - kNearMargin_mm, near_x1 = u.x1 + kNearMargin_mm;
  const float near_y0 = u.y0 - kNearMargin_mm, near_y1 = u.y1 + kNearMargin_mm;
  PixelRect& rect = sums.near_rect;
  for (int v = scan_.row_min; v <= scan_.row_max; ++v) {
    int first_u = -1, last_u = -1;
    for (int uu = scan_.col_min; uu <= scan_.col_max; ++uu) {
      const std::size_t i = cloud.index(uu, v);
      region_of_[i] = -1;
      bool near = false;
      if (cloud.valid[i]) {
        status_[i] = kMeasured;
        const Eigen::Vector3f q = k.rot * (cloud.points[i] - k.origin);
        couch_points_[i] = q;
        vertex_mm_[i] = cloud.distance_mm[i];
        near = q.x() > near_x0 && q.x() < near_x1 && q.y() > near_y0 && q.y() < near_y1;
      } else {
        status_[i] = kNoVertex;
        near = model_[i].count > 0;  // it had a model: it was near (its model point stands in)
      }
      if (!near) continue;
      near_.push(static_cast<std::uint32_t>(i));
      if (first_u < 0) first_u = uu;
      last_u = uu;
      if (cloud.valid[i]) take_point(cloud, k, i, sums);
    }
    if (first_u < 0) continue;
    rect.row_min = std::min(rect.row_min, v);
    rect.row_max = v;
    rect.col_min = std::min(rect.col_min, first_u);
    rect.col_max = std::max(rect.col_max, last_u);
  }
}

void RegionSignalExtractor::estimate_displacements(const PointCloud& cloud, const FrameConstants& k, bool first,
                                                   FrameSums& sums) {
  const std::size_t regions = k.layout.count;
  if (first) {  // the reference frame: zero by definition
    for (std::size_t r = 0; r < regions; ++r) {
      sums.s[r] = sums.member_count[r] > 0 ? 0.0 : kNaN;
      sums.used[r] = sums.member_count[r];
    }
    return;
  }
  for (std::size_t r = 0; r < regions; ++r) sums.s[r] = first_estimate_mm(sums.all[r], sums.near_last[r]);
  // Once more without the outliers against the first estimate.
  std::array<DisplacementSums, kMaxRegions> inliers{};
  for (const std::uint32_t i : members_) {
    const PixelModel& m = model_[i];
    if (!m.in_estimate || m.count == 0) continue;
    const float delta = delta_mm_[i];
    const float limit2 = outlier_limit2(m, k.learning);
    const float wt = weight_of(m);
    const auto first_region = static_cast<std::size_t>(region_of_[i]);
    if (k.layout.disjoint) {  // its one region
      const auto resid = static_cast<float>(delta - sums.s[first_region]);
      if (resid * resid <= limit2) inliers[first_region].add(wt, delta);
      continue;
    }
    const Eigen::Vector3f q = couch_points_[i] + (m.ref_mm - cloud.distance_mm[i]) * couch_ray_[i];
    for (std::size_t r = first_region; r < regions; ++r) {
      if (!(*k.layout.exact)[r].contains(q.x(), q.y())) continue;
      const auto resid = static_cast<float>(delta - sums.s[r]);
      if (resid * resid <= limit2) inliers[r].add(wt, delta);
    }
  }
  for (std::size_t r = 0; r < regions; ++r) {
    const RegionDisplacement d = refined_estimate(sums.s[r], sums.all[r], inliers[r]);
    sums.s[r] = d.displacement_mm;
    sums.used[r] = d.used;
  }
}

std::array<float, kMaxRegions + 1> RegionSignalExtractor::followed_displacements_mm(const FrameSums& sums) {
  // What a pixel of region r follows, at r + 1: the region's displacement (0 while unknown);
  // at 0 the static pixels' (of no region): 0.
  std::array<float, kMaxRegions + 1> follow{};
  for (std::size_t r = 0; r < kMaxRegions; ++r)
    follow[r + 1] = std::isfinite(sums.s[r]) ? static_cast<float>(sums.s[r]) : 0.0f;
  return follow;
}

void RegionSignalExtractor::update_pixel_models(const PointCloud& cloud, const FrameConstants& k, bool first,
                                                bool field, const FrameSums& sums) {
  // Near pixels: outliers, the weights of the displacement field under the volume, and the
  // per-pixel model learns from this frame.
  if (field) field_.clear(sums.near_rect);
  const std::array<float, kMaxRegions + 1> follow_mm = followed_displacements_mm(sums);
  for (const std::uint32_t i : near_) {
    PixelModel& m = model_[i];
    if (m.count > 0) {
      // The vertex from the model: reference (before this frame's update) and the local
      // displacement (set after the field is known).
      vertex_mm_[i] = m.ref_mm;
      if (status_[i] == kNoVertex || field) status_[i] = kModel;
    }
    if (!cloud.valid[i]) continue;
    const float d = cloud.distance_mm[i];
    const int r = region_of_[i];
    const float sr = follow_mm[static_cast<std::size_t>(r + 1)];
    if (m.count == 0) {  // first seen: its reference from this sample; its vertex is measured
      const Eigen::Vector3f ray = cloud.points[i] / d;
      start_pixel_model(m, ray, -k.up_cam.dot(ray), d, sr, r, first, k.learning.frame);
      couch_ray_[i] = k.rot * m.ray();
      continue;
    }
    const float delta = delta_mm_[i];
    const float resid = delta - sr;
    if (resid * resid > outlier_limit2(m, k.learning)) {
      status_[i] = kModel;  // its vertex from the model, never the outlier
      count_outlier(m, d, sr, r, k.learning);
      continue;
    }
    if (field) {
      const float wt = weight_of(m);
      field_.set(i, wt, wt * delta);
    }
    learn_inlier(m, resid, r, k.learning);
  }
}

void RegionSignalExtractor::place_model_vertices(const FrameConstants& k, bool field, const FrameSums& sums) {
  // Model vertices: reference moved by the local displacement (the region's where the
  // neighbourhood has no weighted point).
  const std::array<float, kMaxRegions + 1> follow_mm = followed_displacements_mm(sums);
  for (const std::uint32_t i : near_) {
    if (status_[i] != kModel) continue;
    const PixelModel& m = model_[i];
    const Eigen::Vector3f ray = m.ray();
    // Rounding in the running sums can leave a tiny positive weight where all are zero.
    const float wsum = field ? field_.weight(i) : 0.0f;
    const bool local = field && wsum > 1e-3f * kMinNoiseVar_mm2;
    const float displacement = local ? field_.weighted_mm(i) / wsum : follow_mm[static_cast<std::size_t>(m.region + 1)];
    const float d = vertex_mm_[i] - displacement / m.up;
    vertex_mm_[i] = d;
    couch_points_[i] = k.rot * (ray * d - k.origin);
  }
}

VolumeSums RegionSignalExtractor::accumulate_volumes(const PointCloud& cloud, const FrameConstants& k,
                                                     const PixelRect& near_rect) const {
  // Two triangles per pixel quad, over measured and model vertices, near the regions.
  MeshView mesh;
  mesh.couch_points = couch_points_.data();
  mesh.vertex_mm = vertex_mm_.data();
  mesh.status = status_.data();
  mesh.measured = cloud.valid.data();
  mesh.camera_points = cloud.points.data();
  mesh.models = model_.data();
  mesh.rotation = k.rot;
  mesh.origin = k.origin;
  mesh.edge_mm = k.edge_mm;
  VolumeSums sums;
  // Only quads with a near pixel can reach into a region. The near pixels lie in the near
  // rectangle; one more row and column around it (scanned).
  const int v_lo = std::max(scan_.row_min, near_rect.row_min - 1),
            v_hi = std::min(scan_.row_max - 1, near_rect.row_max);
  const int c_lo = std::max(scan_.col_min, near_rect.col_min - 1),
            c_hi = std::min(scan_.col_max - 1, near_rect.col_max);
  const auto width = static_cast<std::size_t>(cloud.width);
  add_quads(mesh, k.layout, v_lo, v_hi, c_lo, c_hi, width, sums);
  return sums;
}

void RegionSignalExtractor::publish(const SessionGeometry& geometry, const FrameSums& sums, const VolumeSums& volume,
                                    std::array<RegionSignal, kMaxRegions>& out) {
  const double k_min = 1.0 / (1.0 + std::max(0.0, params_.smoothing_max_lag_frames));
  for (std::size_t r = 0; r < static_cast<std::size_t>(geometry.region_count); ++r) {
    RegionSignal& sig = out[r];
    const RegionBox& box = geometry.regions[r];
    sig.valid_points = sums.used[r];
    // The volume is unknown while the per-pixel model is young (it changes the surface's
    // level as it learns: about 2 s on the phantom).
    sig.volume_ml = static_cast<float>(
        smooth_volume_[r].update(frame_ > kVolumeLearningFrames ? volume.volume_ml_of(r) : kNaN, k_min));
    const double area_mm2 = (box.rho0_max_mm - box.rho0_min_mm) * (box.rho1_max_mm - box.rho1_min_mm);
    sig.coverage = area_mm2 > 0.0 ? static_cast<float>(std::min(1.0, volume.covered_mm2_of(r) / area_mm2)) : 0.0f;
    // The region's plane has the couch's orientation: the RMS distance of its points to it
    // is that of their heights about their mean.
    const double n_pts = sums.member_count[r];
    const double h_mean = sums.member_count[r] > 0 ? sums.h_sum[r] / n_pts : 0.0;
    sig.fit_residual_mm = sums.member_count[r] > 1
                              ? static_cast<float>(std::sqrt(std::max(0.0, sums.h_sum2[r] / n_pts - h_mean * h_mean)))
                              : std::numeric_limits<float>::quiet_NaN();
    if (!std::isfinite(sums.s[r]) || sums.used[r] == 0) {
      smooth_displacement_[r].update(kNaN, k_min);
      sig.displacement_mm = sig.distance_mm = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    last_raw_mm_[r] = sums.s[r];
    const double displacement = smooth_displacement_[r].update(sums.s[r], k_min);
    sig.displacement_mm = static_cast<float>(displacement);
    sig.distance_mm = static_cast<float>(plane_distance_mm(geometry, r, sums, h_mean, displacement));
  }
}

double RegionSignalExtractor::plane_distance_mm(const SessionGeometry& geometry, std::size_t r, const FrameSums& sums,
                                                double h_mean_mm, double displacement_mm) {
  // The distance to the camera along the line of sight through the region's fixed centre, of
  // the region's plane: at the first frame with points at their mean height, then moved along
  // the couch normal by the displacement.
  const RegionBox& box = geometry.regions[r];
  const Eigen::Vector3d centre =
      geometry.frame.origin +
      geometry.frame.rotation.transpose() *
          Eigen::Vector3d(0.5 * (box.rho0_min_mm + box.rho0_max_mm), 0.5 * (box.rho1_min_mm + box.rho1_max_mm), 0.0);
  const Eigen::Vector3d ray = centre.normalized();
  const double up_share = -ray.dot(geometry.couch.normal);  // the camera looks down the ray
  if (!std::isfinite(reference_distance_mm_[r]) && sums.member_count[r] > 0 && up_share > 0.1) {
    // The camera is at height -rho2 . origin above the couch; the plane at the points' mean
    // height h, displaced by the displacement since the reference.
    const double camera_height = -geometry.frame.rotation.row(2).dot(geometry.frame.origin);
    const double plane_height = sums.h_shift[r] + h_mean_mm - displacement_mm;
    reference_distance_mm_[r] = (camera_height - plane_height) / up_share;
  }
  return reference_distance_mm_[r] - displacement_mm / up_share;
}

void RegionSignalExtractor::compute(const PointCloud& cloud, const SessionGeometry& geometry,
                                    std::array<RegionSignal, kMaxRegions>& out) {
  FrameConstants k;
  k.rot = geometry.frame.rotation.cast<float>();
  k.origin = geometry.frame.origin.cast<float>();
  k.up_cam = k.rot.row(2).transpose();  // the couch normal in camera coordinates
  k.layout = boxes_of(geometry);
  k.min_height_mm = static_cast<float>(params_.min_height_mm);
  k.edge_mm = static_cast<float>(params_.discontinuity_mm);
  prepare(cloud, k.rot);
  const bool first = !have_reference_;
  ++frame_;
  k.learning.set_memory_frames(params_.reference_frames);
  k.learning.k2 = static_cast<float>(params_.outlier_sigmas * params_.outlier_sigmas);
  k.learning.edge_limit2_mm2 = k.edge_mm * k.edge_mm;
  k.learning.join_frames = std::min(params_.reference_frames, kJoinFrames);
  k.learning.frame = frame_;

  FrameSums sums;
  scan_pixels(cloud, k, first || frame_ % kFullScanFrames == 0, sums);
  estimate_displacements(cloud, k, first, sums);
  const bool field = params_.volume_smoothing_px > 0 && !sums.near_rect.empty();
  update_pixel_models(cloud, k, first, field, sums);
  if (field) field_.smooth(sums.near_rect, params_.volume_smoothing_px);
  place_model_vertices(k, field, sums);
  const VolumeSums volume = accumulate_volumes(cloud, k, sums.near_rect);
  publish(geometry, sums, volume, out);

  if (k.layout.count > 0) have_reference_ = true;
  if (!sums.near_rect.empty()) {
    scan_ = PixelRect{std::max(0, sums.near_rect.row_min - kScanMargin),
                      std::min(cloud.height - 1, sums.near_rect.row_max + kScanMargin),
                      std::max(0, sums.near_rect.col_min - kScanMargin),
                      std::min(cloud.width - 1, sums.near_rect.col_max + kScanMargin)};
  } else {
    scan_ = PixelRect{};  // nothing near: the whole image next time
  }
}

}  // namespace respgate
