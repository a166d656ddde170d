#include "core/scene/couch_detection.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/Geometry>

namespace respgate {

namespace {
constexpr double kDegPerRad = 180.0 / std::numbers::pi;
}

void CouchDetector::decimate(const PointCloud& cloud, const Frame& frame) {
  stride_ = std::max(1, cloud.width / params_.grid_width_px);
  const int gw = cloud.width / stride_, gh = cloud.height / stride_;
  grid_.resize(gw, gh);
  grid_amplitude_.resize(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh));
  for (int v = 0; v < gh; ++v)
    for (int u = 0; u < gw; ++u) {
      const std::size_t src = cloud.index(u * stride_, v * stride_), dst = grid_.index(u, v);
      grid_.points[dst] = cloud.points[src];
      grid_.valid[dst] = cloud.valid[src];
      grid_.distance_mm[dst] = cloud.distance_mm[src];
      grid_amplitude_[dst] = frame.amplitude[src];
    }
}

void CouchDetector::smooth() {
  const PointCloud& cloud = grid_;
  // Separable-free box mean via a running window per pixel; r is small (2), so the direct
  // sum is cheap enough at session start and keeps the code obvious.
  const int w = cloud.width, h = cloud.height, r = params_.smoothing_radius_px;
  smoothed_.resize(cloud.points.size());
  smoothed_valid_.assign(cloud.points.size(), 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t c = cloud.index(u, v);
      if (!cloud.valid[c]) continue;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      int n = 0;
      const float dc = cloud.distance_mm[c];
      for (int dv = -r; dv <= r; ++dv) {
        const int vv = v + dv;
        if (vv < 0 || vv >= h) continue;
        for (int du = -r; du <= r; ++du) {
          const int uu = u + du;
          if (uu < 0 || uu >= w) continue;
          const std::size_t i = cloud.index(uu, vv);
          // Average only over the same surface: skip neighbours across a depth edge.
          if (!cloud.valid[i] || std::abs(cloud.distance_mm[i] - dc) > params_.max_depth_step_mm) continue;
          sum += cloud.points[i];
          ++n;
        }
      }
      smoothed_[c] = sum / static_cast<float>(n);
      smoothed_valid_[c] = 1;
    }
  }
}

void CouchDetector::compute_bins() {
  const int w = grid_.width, h = grid_.height, k = params_.normal_step_px;
  bins_per_axis_ = static_cast<int>(std::ceil(2.0 * params_.max_angle_deg / params_.bin_deg));
  histogram_.assign(static_cast<std::size_t>(bins_per_axis_) * static_cast<std::size_t>(bins_per_axis_), 0.0);
  bin_.assign(grid_.points.size(), -1);
  const auto idx = [w](int u, int v) {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
  };
  const auto max_step = static_cast<float>(params_.max_depth_step_mm);
  for (int v = k; v < h - k; ++v) {
    for (int u = k; u < w - k; ++u) {
      const std::size_t c = idx(u, v), l = idx(u - k, v), r = idx(u + k, v), t = idx(u, v - k), b = idx(u, v + k);
      if (!smoothed_valid_[c] || !smoothed_valid_[l] || !smoothed_valid_[r] || !smoothed_valid_[t] ||
          !smoothed_valid_[b])
        continue;
      const Eigen::Vector3f du = smoothed_[r] - smoothed_[l];
      const Eigen::Vector3f dv = smoothed_[b] - smoothed_[t];
      if (std::abs(du.z()) > max_step || std::abs(dv.z()) > max_step) continue;  // depth edge
      Eigen::Vector3f n = du.cross(dv);
      const float len = n.norm();
      if (!(len > 0.0f)) continue;
      n /= len;
      if (n.dot(smoothed_[c]) > 0.0f) n = -n;  // face the camera
      // The two angles of the normal against the optical axis (-z), about y and about x.
      const double a = std::atan2(static_cast<double>(n.x()), static_cast<double>(-n.z())) * kDegPerRad;
      const double bb = std::atan2(static_cast<double>(n.y()), static_cast<double>(-n.z())) * kDegPerRad;
      if (std::abs(a) >= params_.max_angle_deg || std::abs(bb) >= params_.max_angle_deg) continue;
      const int ia = static_cast<int>((a + params_.max_angle_deg) / params_.bin_deg);
      const int ib = static_cast<int>((bb + params_.max_angle_deg) / params_.bin_deg);
      const int bin = ib * bins_per_axis_ + ia;
      bin_[c] = bin;
      histogram_[static_cast<std::size_t>(bin)] += grid_amplitude_[c];
    }
  }
}

std::size_t CouchDetector::find_peaks(std::array<int, kMaxPeaks>& peaks) const {
  // Histogram smoothed over each bin's 3x3 neighbourhood (a plane whose normal falls on a bin
  // border is not split in two), then local maxima, strongest first.
  const int nb = bins_per_axis_;
  const auto smoothed = [&](int ia, int ib) {
    double s = 0.0;
    for (int db = -1; db <= 1; ++db)
      for (int da = -1; da <= 1; ++da) {
        const int b2 = ib + db, a2 = ia + da;
        if (b2 >= 0 && b2 < nb && a2 >= 0 && a2 < nb) s += histogram_[static_cast<std::size_t>(b2 * nb + a2)];
      }
    return s;
  };
  std::array<double, kMaxPeaks> weights{};
  std::size_t count = 0;
  for (int ib = 0; ib < nb; ++ib)
    for (int ia = 0; ia < nb; ++ia) {
      const double s = smoothed(ia, ib);
      if (!(s > 0.0)) continue;
      bool is_max = true;
      for (int db = -2; db <= 2 && is_max; ++db)
        for (int da = -2; da <= 2 && is_max; ++da) {
          if ((da == 0 && db == 0) || ib + db < 0 || ib + db >= nb || ia + da < 0 || ia + da >= nb) continue;
          const double o = smoothed(ia + da, ib + db);
          // Ties go to the bin that comes first, so a flat top yields one peak.
          if (o > s || (o == s && (db < 0 || (db == 0 && da < 0)))) is_max = false;
        }
      if (!is_max) continue;
      std::size_t pos = count < kMaxPeaks ? count : kMaxPeaks;
      while (pos > 0 && weights[pos - 1] < s) --pos;
      if (pos >= kMaxPeaks) continue;
      for (std::size_t j = std::min(count, kMaxPeaks - 1); j > pos; --j) {
        weights[j] = weights[j - 1];
        peaks[j] = peaks[j - 1];
      }
      weights[pos] = s;
      peaks[pos] = ib * nb + ia;
      count = std::min(count + 1, kMaxPeaks);
    }
  // Peaks far weaker than the strongest are noise.
  while (count > 1 && weights[count - 1] < 0.05 * weights[0]) --count;
  return count;
}

std::optional<PlaneFit> CouchDetector::refine(const PointCloud& cloud, PlaneAccumulator acc, bool write_mask) {
  // Refinement on every valid point near the plane, not only the component's: the couch is
  // often visible only as narrow strips beside the patient, whose normals the grid cannot
  // resolve, and those strips hold the lever arm that fixes the plane's tilt. A parallel
  // plane (the floor, a torso top) is far outside the tolerance.
  std::optional<PlaneFit> fit = acc.fit();
  const std::size_t full = cloud.points.size();
  for (int iteration = 0; iteration < 3 && fit; ++iteration) {
    const double tolerance = std::max(2.5 * fit->rms_mm, params_.inlier_mm);
    const Plane plane = fit->plane;
    acc.reset(acc.centroid());
    const bool last = iteration == 2;
    if (write_mask && last) std::fill(mask_.begin(), mask_.end(), std::uint8_t{0});
    for (std::size_t i = 0; i < full; ++i) {
      if (!cloud.valid[i]) continue;
      if (std::abs(plane.signed_distance(cloud.points[i])) > tolerance) continue;
      acc.add(cloud.points[i]);
      if (write_mask && last) mask_[i] = 1;
    }
    fit = acc.fit();
  }
  return fit;
}

double CouchDetector::share_far_above(const PointCloud& cloud, const Plane& plane) const {
  std::size_t above = 0, valid = 0;
  for (std::size_t i = 0; i < cloud.points.size(); i += 3) {  // every third point is plenty
    if (!cloud.valid[i]) continue;
    ++valid;
    const double h = plane.signed_distance(cloud.points[i]);
    if (h >= params_.far_above_mm && h <= params_.far_above_mm + 2500.0) ++above;
  }
  return valid ? static_cast<double>(above) / static_cast<double>(valid) : 0.0;
}

std::string CouchDetector::describe_candidates() const {
  std::string out;
  char line[160];
  for (std::size_t k = 0; k < candidate_count_; ++k) {
    const Candidate& c = candidates_[k];
    std::snprintf(line, sizeof line,
                  "plane %zu: %.1f mm away, rms %.1f mm, seed %zu px, %zu points on it, %.1f%% of points far above\n",
                  k, c.fit.plane.offset, c.fit.rms_mm, c.component_pixels, c.fit.count, 100.0 * c.far_above_share);
    out += line;
  }
  return out;
}

bool CouchDetector::in_peak(std::size_t i, int peak) const {
  const int nb = bins_per_axis_;
  const int b = bin_[i];
  return b >= 0 && std::abs(b % nb - peak % nb) <= 1 && std::abs(b / nb - peak / nb) <= 1;
}

CouchDetector::Component CouchDetector::fill_component(std::size_t seed, int label, int peak) {
  const int w = grid_.width, h = grid_.height;
  std::size_t qhead = 0, qtail = 0;
  queue_[qtail++] = static_cast<std::uint32_t>(seed);
  label_[seed] = label;
  double weight = 0.0;
  while (qhead < qtail) {
    const std::size_t c = queue_[qhead++];
    weight += grid_amplitude_[c];
    const int u = static_cast<int>(c % static_cast<std::size_t>(w)),
              v = static_cast<int>(c / static_cast<std::size_t>(w));
    const int nu[4] = {u - 1, u + 1, u, u};
    const int nv[4] = {v, v, v - 1, v + 1};
    for (int j = 0; j < 4; ++j) {
      if (nu[j] < 0 || nu[j] >= w || nv[j] < 0 || nv[j] >= h) continue;
      const std::size_t m = grid_.index(nu[j], nv[j]);
      if (label_[m] >= 0 || !in_peak(m, peak)) continue;
      label_[m] = label;
      queue_[qtail++] = static_cast<std::uint32_t>(m);
    }
  }
  return {label, weight, qtail};
}

std::size_t CouchDetector::heaviest_components(int peak, Components& best) {
  // Connected components of the peak's pixels: parallel planes (couch, floor, a flat torso
  // top) share a peak but not a component.
  const std::size_t n = grid_.points.size();
  std::fill(label_.begin(), label_.end(), -1);
  std::size_t kept = 0;
  int next_label = 0;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (label_[seed] >= 0 || !in_peak(seed, peak)) continue;
    const Component c = fill_component(seed, next_label++, peak);
    if (static_cast<double>(c.size) < params_.min_seed_share * static_cast<double>(n)) continue;
    // Keep the heaviest components of this peak, heaviest first.
    std::size_t pos = std::min(kept, kComponentsPerPeak);
    while (pos > 0 && best[pos - 1].weight < c.weight) --pos;
    if (pos < kComponentsPerPeak) {
      for (std::size_t j = std::min(kept, kComponentsPerPeak - 1); j > pos; --j) best[j] = best[j - 1];
      best[pos] = c;
      kept = std::min(kept + 1, kComponentsPerPeak);
    }
  }
  return kept;
}

void CouchDetector::add_candidate(const PointCloud& cloud, const Component& component, double min_support) {
  // Least-squares plane through every raw point in the component's cells, then refined.
  const int w = grid_.width, h = grid_.height;
  PlaneAccumulator acc;
  bool shifted = false;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.valid[i]) continue;
    const int u = static_cast<int>(i % static_cast<std::size_t>(cloud.width)) / stride_;
    const int v = static_cast<int>(i / static_cast<std::size_t>(cloud.width)) / stride_;
    if (u >= w || v >= h || label_[grid_.index(u, v)] != component.label) continue;
    if (!shifted) {
      acc.reset(cloud.points[i].cast<double>());
      shifted = true;
    }
    acc.add(cloud.points[i]);
  }
  const std::optional<PlaneFit> fit = refine(cloud, acc, false);
  if (!fit || static_cast<double>(fit->count) < min_support) return;
  // Pieces of one plane (the strips of couch beside the patient, the floor left and right
  // of the couch) refine to nearly the same plane: keep the one that more points support
  // (a piece seen alone can settle slightly tilted), not the one that came first.
  Candidate* slot = nullptr;
  for (std::size_t j = 0; j < candidate_count_ && !slot; ++j)
    if (std::abs(candidates_[j].fit.plane.offset - fit->plane.offset) < params_.inlier_mm &&
        candidates_[j].fit.plane.normal.dot(fit->plane.normal) > 0.9994)  // 2 degrees
      slot = &candidates_[j];
  if (slot && slot->fit.count >= fit->count) return;
  if (!slot) slot = &candidates_[candidate_count_++];
  slot->fit = *fit;
  slot->acc = acc;
  slot->component_pixels = component.size * static_cast<std::size_t>(stride_ * stride_);
  slot->far_above_share = share_far_above(cloud, fit->plane);
}

const CouchDetector::Candidate* CouchDetector::choose_couch() const {
  // The floor has the couch and the patient a metre above it; a flat torso top or a box on the
  // couch lies above the couch, so of the remaining planes the couch is the one farthest from
  // the camera.
  const Candidate* chosen = nullptr;
  for (std::size_t k = 0; k < candidate_count_; ++k) {
    const Candidate& c = candidates_[k];
    if (c.far_above_share > params_.max_far_above_share || c.fit.rms_mm > params_.max_rms_mm) continue;
    if (!chosen || c.fit.plane.offset > chosen->fit.plane.offset) chosen = &c;
  }
  return chosen;
}

std::optional<CouchDetection> CouchDetector::detect(const PointCloud& cloud, const Frame& frame) {
  decimate(cloud, frame);
  smooth();
  compute_bins();
  const std::size_t n = grid_.points.size();
  candidate_count_ = 0;
  label_.resize(n);
  queue_.resize(n);

  const double min_support = params_.min_share * static_cast<double>(cloud.points.size());
  std::array<int, kMaxPeaks> peaks{};
  const std::size_t peak_count = find_peaks(peaks);
  for (std::size_t p = 0; p < peak_count; ++p) {
    Components best{};
    const std::size_t kept = heaviest_components(peaks[p], best);
    for (std::size_t k = 0; k < kept && candidate_count_ < kMaxCandidates; ++k)
      add_candidate(cloud, best[k], min_support);
  }

  const Candidate* chosen = choose_couch();
  if (!chosen) return std::nullopt;
  mask_.resize(cloud.points.size());
  const std::optional<PlaneFit> fit = refine(cloud, chosen->acc, true);
  if (!fit || static_cast<double>(fit->count) < min_support) return std::nullopt;
  CouchDetection out;
  out.fit = *fit;
  out.component_pixels = chosen->component_pixels;
  out.support_pixels = fit->count;
  out.candidates = candidate_count_;
  return out;
}

}  // namespace respgate
