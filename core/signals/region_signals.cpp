#include "core/signals/region_signals.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace respgate {

double triangle_volume_ml(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  // Couch coordinates: x, y in the couch plane, z the height above it.
  const double area_mm2 = 0.5 * std::abs(static_cast<double>((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())));
  const double mean_height_mm = (static_cast<double>(a.z()) + b.z() + c.z()) / 3.0;
  return area_mm2 * mean_height_mm * 1e-3;  // mm^3 -> ml
}

ClippedTriangle clip_triangle_to_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                     const RegionBox& box) {
  // Sutherland-Hodgman against the four half-planes of the rectangle; the height (z) is
  // interpolated along the clipped edges, exact because it is linear over the triangle.
  // A triangle clipped by a rectangle has at most 3 + 4 vertices.
  constexpr int kMax = 8;
  std::array<Eigen::Vector3d, kMax> poly_a{}, poly_b{};
  poly_a[0] = a;
  poly_a[1] = b;
  poly_a[2] = c;
  int n = 3;
  Eigen::Vector3d* in = poly_a.data();
  Eigen::Vector3d* out = poly_b.data();
  const auto clip = [&](int axis, double limit, bool keep_above) {
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = in[i];
      const Eigen::Vector3d& q = in[(i + 1) % n];
      const double dp = keep_above ? p[axis] - limit : limit - p[axis];
      const double dq = keep_above ? q[axis] - limit : limit - q[axis];
      const bool p_in = dp >= 0.0, q_in = dq >= 0.0;
      if (p_in) out[m++] = p;
      if (p_in != q_in) {
        const double t = dp / (dp - dq);
        Eigen::Vector3d x = p + t * (q - p);
        x[axis] = limit;  // exactly on the border
        out[m++] = x;
      }
    }
    n = m;
    std::swap(in, out);
  };
  clip(0, box.rho0_min_mm, true);
  if (n >= 3) clip(0, box.rho0_max_mm, false);
  if (n >= 3) clip(1, box.rho1_min_mm, true);
  if (n >= 3) clip(1, box.rho1_max_mm, false);
  ClippedTriangle r;
  if (n < 3) return r;
  // Fan from in[0]: a convex polygon; the sub-triangles' signed areas share one sign. Each
  // sub-triangle's area times its mean height is exact for a linear height.
  double area2 = 0.0, volume2 = 0.0;
  for (int i = 1; i + 1 < n; ++i) {
    const Eigen::Vector3d& p = in[0];
    const Eigen::Vector3d& q = in[i];
    const Eigen::Vector3d& s = in[i + 1];
    const double cross = (q.x() - p.x()) * (s.y() - p.y()) - (s.x() - p.x()) * (q.y() - p.y());
    area2 += cross;
    volume2 += cross * (p.z() + q.z() + s.z()) / 3.0;
  }
  const double sign = area2 < 0.0 ? -1.0 : 1.0;
  r.area_mm2 = 0.5 * sign * area2;
  r.volume_ml = 0.5 * sign * volume2 * 1e-3;
  return r;
}

namespace {

// status_, per pixel and frame: which vertex the pixel gives the volume's mesh.
constexpr std::uint8_t kNoVertex = 0;  // invalid and without a model: no triangles
constexpr std::uint8_t kMeasured = 1;  // its measured point
constexpr std::uint8_t kModel = 2;     // its model point (reference + local displacement)

constexpr float kMinNoiseVar_mm2 = 0.01f;         // weights stop growing below 0.1 mm of noise
constexpr std::uint16_t kMinVarianceSamples = 4;  // before that a pixel's variances are not used
constexpr std::uint16_t kMaxCount = 60000;
// A pixel first seen after the reference frame joins the estimate after learning this long.
constexpr int kJoinFrames = 32;
constexpr std::uint8_t kOutlierFramesToRelearn = 8;
// Pixels this far outside the union of the regions (couch plane) matter for no signal: no
// model, no triangles. Far more than a pixel's footprint, so that no triangle reaching into a
// region is lost.
constexpr float kNearMargin_mm = 50.0f;
constexpr std::uint32_t kVolumeLearningFrames = 48;
// The image rectangle scanned: the last frame's near pixels and this margin (pixels).
constexpr int kScanMargin = 8;
constexpr std::uint32_t kFullScanFrames = 64;

// The signal smoother's statistics: running means over about this many frames, and no
// smoothing before this many frames.
constexpr double kSmootherBeta = 1.0 / 64.0;
constexpr std::uint32_t kSmootherWarmup = 16;

}  // namespace

double RegionSignalExtractor::Smoother::update(double y, double k_min) {
  if (!std::isfinite(y)) {
    chain = 0;  // the differences start again after the gap
    return y;
  }
  if (n == 0) {
    x = s1 = y;
    n = chain = 1;
    return y;
  }
  if (chain >= 1) {
    const double d1 = y - s1;
    const double b1 = std::max(1.0 / static_cast<double>(n), kSmootherBeta);
    d1_var += b1 * (d1 * d1 - d1_var);
    if (chain >= 2) {
      // Second differences: the noise (variance 6 r for white noise) with hardly any of the
      // breathing; clipped, so that a cough does not pass for noise.
      const double d2 = y - 2.0 * s1 + s2;
      ++n2;
      const double b2 = std::max(1.0 / static_cast<double>(n2), kSmootherBeta);
      const double d2sq = n2 > kSmootherWarmup ? std::min(d2 * d2, 16.0 * d2_var) : d2 * d2;
      d2_var += b2 * (d2sq - d2_var);
    }
  }
  s2 = s1;
  s1 = y;
  ++chain;
  ++n;
  double k = 1.0;
  const double r = d2_var / 6.0;
  if (n2 >= kSmootherWarmup && r > 0.0 && k_min < 1.0) {
    // The steady-state gain of a Kalman filter for a random walk (variance q per frame) seen
    // in white noise (variance r): the more the signal moves between frames against the
    // noise, the less it is smoothed.
    const double q = std::max(0.0, d1_var - 2.0 * r);
    const double lambda = q / r;
    k = std::clamp(0.5 * (-lambda + std::sqrt(lambda * lambda + 4.0 * lambda)), k_min, 1.0);
    // A step the filter does not expect (cough, patient or couch motion) passes at once:
    // innovation beyond 4 sigma of its steady-state variance r / (1 - k).
    const double innovation = y - x;
    if (k < 1.0 && innovation * innovation > 16.0 * r / (1.0 - k)) k = 1.0;
  }
  gain = k;
  x += k * (y - x);
  return x;
}

void RegionSignalExtractor::compute(const PointCloud& cloud, const SessionGeometry& geometry,
                                    std::array<RegionSignal, kMaxRegions>& out) {
  const std::size_t n = cloud.points.size();
  const int w = cloud.width, h = cloud.height;
  if (model_.size() != n || col_w_.size() != static_cast<std::size_t>(w)) {  // a new camera size: sized once, here
    couch_points_.resize(n);
    region_of_.resize(n);
    delta_mm_.resize(n);
    vertex_mm_.resize(n);
    status_.resize(n);
    w_.resize(n);
    wd_.resize(n);
    row_w_.resize(n);
    row_wd_.resize(n);
    col_w_.resize(static_cast<std::size_t>(w));
    col_wd_.resize(static_cast<std::size_t>(w));
    model_.resize(n);
    members_.reserve(n);
    near_.reserve(n);
    have_reference_ = false;
  }
  const bool first = !have_reference_;
  if (first) {
    std::fill(model_.begin(), model_.end(), PixelModel{});
    frame_ = 0;
    reference_distance_mm_.fill(std::numeric_limits<double>::quiet_NaN());
    last_raw_mm_.fill(0.0);
    smooth_displacement_.fill(Smoother{});
    smooth_volume_.fill(Smoother{});
  }
  ++frame_;
  const auto regions = static_cast<std::size_t>(geometry.region_count);
  // Heights of the region's points above the couch (their sum and sum of squares, shifted by
  // the first point's height for conditioning): the fit residual and the plane's distance.
  std::array<double, kMaxRegions> h_shift{}, h_sum{}, h_sum2{};
  std::array<double, kMaxRegions> volume_ml{}, volume6_mm3{};  // the latter: whole triangles, 6 x their volume
  std::array<double, kMaxRegions> covered_mm2{}, covered2_mm2{};
  // Disjoint regions (halves, grids, most custom layouts): a point or a whole triangle belongs
  // to one region at most, so the search stops at the first. Union bounds: a quick reject.
  bool disjoint = true;
  double u0_min = std::numeric_limits<double>::infinity(), u0_max = -u0_min, u1_min = u0_min, u1_max = -u0_min;
  for (std::size_t r = 0; r < regions; ++r) {
    const RegionBox& a = geometry.regions[r];
    u0_min = std::min(u0_min, a.rho0_min_mm);
    u0_max = std::max(u0_max, a.rho0_max_mm);
    u1_min = std::min(u1_min, a.rho1_min_mm);
    u1_max = std::max(u1_max, a.rho1_max_mm);
    for (std::size_t k = 0; k < r; ++k) {
      const RegionBox& b = geometry.regions[k];
      if (a.rho0_min_mm < b.rho0_max_mm && b.rho0_min_mm < a.rho0_max_mm && a.rho1_min_mm < b.rho1_max_mm &&
          b.rho1_min_mm < a.rho1_max_mm)
        disjoint = false;
    }
  }
  const auto near_x0 = static_cast<float>(u0_min) - kNearMargin_mm, near_x1 = static_cast<float>(u0_max) + kNearMargin_mm;
  const auto near_y0 = static_cast<float>(u1_min) - kNearMargin_mm, near_y1 = static_cast<float>(u1_max) + kNearMargin_mm;

  const Eigen::Matrix3f rot = geometry.frame.rotation.cast<float>();
  const Eigen::Vector3f origin = geometry.frame.origin.cast<float>();
  const Eigen::Vector3f up_cam = rot.row(2).transpose();  // the couch normal in camera coordinates
  const auto min_height = static_cast<float>(params_.min_height_mm);
  const auto k2 = static_cast<float>(params_.outlier_sigmas * params_.outlier_sigmas);
  const auto ray_of = [](const PixelModel& m) { return Eigen::Vector3f(m.ray_x, m.ray_y, m.ray_z); };
  // Squared residual beyond which a point is an outlier: outlier_sigmas of its own residual
  // while that is known, else a depth step as large as an occluding edge.
  const auto edge_mm = static_cast<float>(params_.discontinuity_mm);
  const auto edge_limit2 = edge_mm * edge_mm;
  const auto outlier_limit2 = [&](const PixelModel& m) {
    return m.diff_count >= kMinVarianceSamples ? k2 * std::max(m.resid_var, kMinNoiseVar_mm2) : edge_limit2;
  };
  const auto weight_of = [](const PixelModel& m) {
    return m.diff_count >= kMinVarianceSamples ? 1.0f / std::max(m.noise_var, kMinNoiseVar_mm2) : 0.0f;
  };

  // Pass 1: couch coordinates; the pixels near the regions; membership; each point's
  // displacement against its reference; the regions' weighted sums, of all points and of those
  // within an edge step (discontinuity_mm) of the region's last displacement (flying pixels
  // are off by far more, and may be many in one frame).
  struct Sums {
    double w = 0.0, wd = 0.0;  // weighted (points that know their noise)
    double u = 0.0;            // unweighted
    std::uint32_t w_count = 0, u_count = 0;
    void add(float wt, float delta) {
      u += delta;
      ++u_count;
      if (wt > 0.0f) {
        w += wt;
        wd += static_cast<double>(wt) * delta;
        ++w_count;
      }
    }
  };
  std::array<Sums, kMaxRegions> all{}, near_last{};
  std::array<std::uint32_t, kMaxRegions> member_count{};
  members_.clear();
  near_.clear();
  int row_min = h, row_max = -1, col_min = w, col_max = -1;
  // The pixels near the regions stay where they are in the image (the regions are fixed in
  // couch coordinates): only the last frame's near rectangle and a margin are scanned, the
  // whole image at the first frame and every kFullScanFrames.
  if (first || frame_ % kFullScanFrames == 0 || scan_v1_ < scan_v0_) {
    scan_v0_ = scan_u0_ = 0;
    scan_v1_ = h - 1;
    scan_u1_ = w - 1;
  }
  for (int v = scan_v0_; v <= scan_v1_; ++v)
    for (int u = scan_u0_; u <= scan_u1_; ++u) {
      const std::size_t i = cloud.index(u, v);
      region_of_[i] = -1;
      const PixelModel& m = model_[i];
      bool near = false;
      if (cloud.valid[i]) {
        status_[i] = kMeasured;
        const Eigen::Vector3f q = rot * (cloud.points[i] - origin);
        couch_points_[i] = q;
        vertex_mm_[i] = cloud.distance_mm[i];
        near = q.x() > near_x0 && q.x() < near_x1 && q.y() > near_y0 && q.y() < near_y1;
      } else {
        status_[i] = kNoVertex;
        near = m.count > 0;  // it had a model: it was near (its model point stands in)
      }
      if (!near) continue;
      near_.push_back(static_cast<std::uint32_t>(i));
      row_min = std::min(row_min, v);
      row_max = std::max(row_max, v);
      col_min = std::min(col_min, u);
      col_max = std::max(col_max, u);
      if (!cloud.valid[i]) continue;
      // Membership by the pixel's reference point (its surface at zero displacement), not by
      // its current, noisy point: which points a region averages must not depend on their
      // noise (a point taken only when its noise pushed it in would bias the mean, and the
      // reference learning would turn that bias into a drift).
      Eigen::Vector3f q = couch_points_[i];
      float delta = 0.0f;
      if (m.count > 0) {
        const float step = m.ref_mm - cloud.distance_mm[i];  // along the ray, to the reference point
        delta = step * -up_cam.dot(ray_of(m));
        q += step * (rot * ray_of(m));
      }
      delta_mm_[i] = delta;
      if (q.z() < min_height) continue;  // the couch
      for (std::size_t r = 0; r < regions; ++r) {
        if (!geometry.regions[r].contains(q.x(), q.y())) continue;
        if (region_of_[i] < 0) {
          region_of_[i] = static_cast<std::int8_t>(r);
          members_.push_back(static_cast<std::uint32_t>(i));
        }
        if (member_count[r] == 0) h_shift[r] = couch_points_[i].z();
        const double hz = couch_points_[i].z() - h_shift[r];
        h_sum[r] += hz;
        h_sum2[r] += hz * hz;
        ++member_count[r];
        if (m.count > 0 && m.in_estimate) {
          const float wt = weight_of(m);
          all[r].add(wt, delta);
          if (std::abs(delta - static_cast<float>(last_raw_mm_[r])) <= edge_mm) near_last[r].add(wt, delta);
        }
        if (disjoint) break;
      }
    }

  // The regions' displacements: weighted (uniform while no pixel knows its noise yet); first
  // over the points near the last displacement (unless they are the minority: the whole
  // region jumped), then once more without the outliers against that first estimate.
  std::array<double, kMaxRegions> s{};
  std::array<std::uint32_t, kMaxRegions> used{};
  const auto mean_of = [](const Sums& x) { return x.w_count > 0 ? x.wd / x.w : x.u / x.u_count; };
  for (std::size_t r = 0; r < regions; ++r) {
    if (first) {  // the reference frame: zero by definition
      s[r] = member_count[r] > 0 ? 0.0 : std::numeric_limits<double>::quiet_NaN();
      used[r] = member_count[r];
    } else if (all[r].u_count == 0) {
      s[r] = std::numeric_limits<double>::quiet_NaN();
    } else {
      const bool majority = all[r].w_count > 0 ? 2.0 * near_last[r].w > all[r].w : 2 * near_last[r].u_count > all[r].u_count;
      s[r] = mean_of(majority ? near_last[r] : all[r]);
    }
  }
  if (!first) {
    std::array<Sums, kMaxRegions> inliers{};
    for (const std::uint32_t i : members_) {
      const PixelModel& m = model_[i];
      if (!m.in_estimate || m.count == 0) continue;
      const float delta = delta_mm_[i];
      const float limit2 = outlier_limit2(m);
      const float wt = weight_of(m);
      const auto first_region = static_cast<std::size_t>(region_of_[i]);
      if (disjoint) {  // its one region
        const auto resid = static_cast<float>(delta - s[first_region]);
        if (resid * resid <= limit2) inliers[first_region].add(wt, delta);
        continue;
      }
      const Eigen::Vector3f q = couch_points_[i] + (m.ref_mm - cloud.distance_mm[i]) * (rot * ray_of(m));
      for (std::size_t r = first_region; r < regions; ++r) {
        if (!geometry.regions[r].contains(q.x(), q.y())) continue;
        const auto resid = static_cast<float>(delta - s[r]);
        if (resid * resid <= limit2) inliers[r].add(wt, delta);
      }
    }
    for (std::size_t r = 0; r < regions; ++r) {
      // No inliers at all (cannot happen against their own mean, but for safety): the first
      // estimate stays.
      if (inliers[r].u_count > 0 && (inliers[r].w_count > 0 || all[r].w_count == 0)) s[r] = mean_of(inliers[r]);
      // Without weighted points (the first frames, before the points know their noise) the
      // unweighted mean stands in.
      used[r] = all[r].w_count > 0 ? inliers[r].w_count : inliers[r].u_count;
    }
  }

  // Pass 2, near pixels: outliers, the weights of the displacement field under the volume,
  // and the per-pixel model learns from this frame.
  const bool field = params_.volume_smoothing_px > 0 && row_max >= row_min;
  if (field)
    for (int v = row_min; v <= row_max; ++v) {
      std::fill_n(w_.begin() + static_cast<std::ptrdiff_t>(cloud.index(col_min, v)), col_max - col_min + 1, 0.0f);
      std::fill_n(wd_.begin() + static_cast<std::ptrdiff_t>(cloud.index(col_min, v)), col_max - col_min + 1, 0.0f);
    }
  const float beta_min = 1.0f / static_cast<float>(std::max(1, params_.reference_frames));
  const auto region_s = [&](int r) {
    return r >= 0 && std::isfinite(s[static_cast<std::size_t>(r)]) ? static_cast<float>(s[static_cast<std::size_t>(r)]) : 0.0f;
  };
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
    const float sr = region_s(r);
    if (m.count == 0) {  // first seen: its reference from this sample; its vertex is measured
      const Eigen::Vector3f ray = cloud.points[i] / d;
      m.ray_x = ray.x();
      m.ray_y = ray.y();
      m.ray_z = ray.z();
      m.ref_mm = d + sr / -up_cam.dot(ray);
      m.count = 1;
      m.region = static_cast<std::int8_t>(r);
      m.in_estimate = first ? 1 : 0;
      m.last_frame = frame_;
      m.last_resid = 0.0f;
      continue;
    }
    const float up = -up_cam.dot(ray_of(m));
    const float delta = delta_mm_[i];
    const float resid = delta - sr;
    const float limit2 = outlier_limit2(m);
    const bool outlier = resid * resid > limit2;
    if (outlier) {
      status_[i] = kModel;  // its vertex from the model, never the outlier
      // Rejected kOutlierFramesToRelearn frames in a row, it is the reference that is wrong
      // (the pixel was flying when it was taken, or the surface there changed): it learns its
      // reference again from this sample (its residual to it is 0), out of the estimate.
      if (++m.outlier_run >= kOutlierFramesToRelearn) {
        const PixelModel old = m;
        m = PixelModel{};
        m.ray_x = old.ray_x;
        m.ray_y = old.ray_y;
        m.ray_z = old.ray_z;
        m.ref_mm = d + sr / up;
        m.count = 1;
        m.region = static_cast<std::int8_t>(r);
        m.last_frame = frame_;
      }
      continue;
    }
    if (field) {
      const float wt = weight_of(m);
      w_[i] = wt;
      wd_[i] = wt * delta;
    }
    m.outlier_run = 0;
    // The reference learns: a running mean of the sample's distance at zero displacement.
    m.ref_mm -= std::max(1.0f / static_cast<float>(m.count + 1), beta_min) * resid / up;
    if (m.count < kMaxCount) ++m.count;
    m.region = static_cast<std::int8_t>(r);
    if (!m.in_estimate && m.count >= std::min(params_.reference_frames, kJoinFrames)) m.in_estimate = 1;
    if (m.last_frame + 1 == frame_) {
      const float diff = resid - m.last_resid;
      if (m.diff_count < kMaxCount) ++m.diff_count;
      const float beta_v = std::max(1.0f / static_cast<float>(m.diff_count), beta_min);
      m.noise_var += beta_v * (0.5f * diff * diff - m.noise_var);
      const float r2 = m.diff_count > kMinVarianceSamples ? std::min(resid * resid, k2 * m.resid_var) : resid * resid;
      m.resid_var += beta_v * (r2 - m.resid_var);
    }
    m.last_resid = resid;
    m.last_frame = frame_;
  }

  // The displacement field under the volume: the inverse-variance weighted mean of the
  // points' displacements over (2R+1)^2 pixels (separable running sums over the near rows and
  // columns). A noisy pixel (grazing flank, edge) then moves with its better neighbours, and a
  // missing or rejected one with its neighbours.
  if (field) {
    const int radius = params_.volume_smoothing_px;
    for (int v = row_min; v <= row_max; ++v) {  // along rows
      double sw = 0.0, swd = 0.0;
      const std::size_t row = cloud.index(0, v);
      for (int u = col_min; u <= std::min(col_max, col_min + radius - 1); ++u) {
        sw += w_[row + static_cast<std::size_t>(u)];
        swd += wd_[row + static_cast<std::size_t>(u)];
      }
      for (int u = col_min; u <= col_max; ++u) {
        const int in = u + radius, gone = u - radius - 1;
        if (in <= col_max) {
          sw += w_[row + static_cast<std::size_t>(in)];
          swd += wd_[row + static_cast<std::size_t>(in)];
        }
        if (gone >= col_min) {
          sw -= w_[row + static_cast<std::size_t>(gone)];
          swd -= wd_[row + static_cast<std::size_t>(gone)];
        }
        row_w_[row + static_cast<std::size_t>(u)] = static_cast<float>(sw);
        row_wd_[row + static_cast<std::size_t>(u)] = static_cast<float>(swd);
      }
    }
    // Along columns, into w_ and wd_: running sums per column, row after row (in memory order).
    const auto cols = static_cast<std::size_t>(col_max - col_min + 1);
    std::fill_n(col_w_.begin(), cols, 0.0);
    std::fill_n(col_wd_.begin(), cols, 0.0);
    const auto add_row = [&](int v, double sign) {
      const std::size_t row = cloud.index(col_min, v);
      for (std::size_t c = 0; c < cols; ++c) {
        col_w_[c] += sign * row_w_[row + c];
        col_wd_[c] += sign * row_wd_[row + c];
      }
    };
    for (int v = row_min; v <= std::min(row_max, row_min + radius - 1); ++v) add_row(v, 1.0);
    for (int v = row_min; v <= row_max; ++v) {
      if (v + radius <= row_max) add_row(v + radius, 1.0);
      if (v - radius - 1 >= row_min) add_row(v - radius - 1, -1.0);
      const std::size_t row = cloud.index(col_min, v);
      for (std::size_t c = 0; c < cols; ++c) {
        w_[row + c] = static_cast<float>(col_w_[c]);
        wd_[row + c] = static_cast<float>(col_wd_[c]);
      }
    }
  }
  // Model vertices: reference moved by the local displacement (the region's where the
  // neighbourhood has no weighted point).
  for (const std::uint32_t i : near_) {
    if (status_[i] != kModel) continue;
    const PixelModel& m = model_[i];
    const Eigen::Vector3f ray = ray_of(m);
    const float up = -up_cam.dot(ray);
    // Rounding in the running sums can leave a tiny positive weight where all are zero.
    const bool local = field && w_[i] > 1e-3f * kMinNoiseVar_mm2;
    const float displacement = local ? wd_[i] / w_[i] : region_s(m.region);
    const float d = vertex_mm_[i] - displacement / up;
    vertex_mm_[i] = d;
    couch_points_[i] = rot * (ray * d - origin);
  }

  // Volume: two triangles per pixel quad, over measured and model vertices, near the regions.
  // The boxes in float for the tests, the same for every triangle (a border rounded by less
  // than a micrometre); straddling triangles are clipped in double at the exact borders.
  struct FloatBox {
    float x0, x1, y0, y1;
  };
  std::array<FloatBox, kMaxRegions> boxes{};
  for (std::size_t r = 0; r < regions; ++r) {
    const RegionBox& b = geometry.regions[r];
    boxes[r] = {static_cast<float>(b.rho0_min_mm), static_cast<float>(b.rho0_max_mm), static_cast<float>(b.rho1_min_mm),
                static_cast<float>(b.rho1_max_mm)};
  }
  const FloatBox union_box{static_cast<float>(u0_min), static_cast<float>(u0_max), static_cast<float>(u1_min),
                           static_cast<float>(u1_max)};
  const auto edge = static_cast<float>(params_.discontinuity_mm);
  const auto camera_point = [&](std::size_t i) -> Eigen::Vector3f {
    return status_[i] == kMeasured ? cloud.points[i] : Eigen::Vector3f(ray_of(model_[i]) * vertex_mm_[i]);
  };
  const auto add_triangle = [&](std::size_t ia, std::size_t ib, std::size_t ic) {
    if (status_[ia] == kNoVertex || status_[ib] == kNoVertex || status_[ic] == kNoVertex) return;
    const bool measured = cloud.valid[ia] && cloud.valid[ib] && cloud.valid[ic];
    const std::size_t idx[3] = {ia, ib, ic};
    Eigen::Vector3f q[3] = {couch_points_[ia], couch_points_[ib], couch_points_[ic]};
    const float d[3] = {vertex_mm_[ia], vertex_mm_[ib], vertex_mm_[ic]};
    const float d_near = std::min({d[0], d[1], d[2]});
    if (std::max({d[0], d[1], d[2]}) - d_near > edge) {
      // Occluding edge: foreground vertices are those near the nearest one.
      float fg_sum = 0.0f;
      int fg = 0;
      for (float dk : d)
        if (dk - d_near <= edge) {
          fg_sum += dk;
          ++fg;
        }
      const float fg_distance = fg_sum / static_cast<float>(fg);
      for (int k = 0; k < 3; ++k)
        if (d[k] - d_near > edge) {
          const Eigen::Vector3f moved = camera_point(idx[k]) * (fg_distance / d[k]);
          // Keep the background's height, move only its position in the couch plane.
          const Eigen::Vector3f mq = rot * (moved - origin);
          q[k] = Eigen::Vector3f(mq.x(), mq.y(), q[k].z());
        }
    }
    // Couch-plane bounds of the triangle.
    const float x_min = std::min({q[0].x(), q[1].x(), q[2].x()}), x_max = std::max({q[0].x(), q[1].x(), q[2].x()});
    const float y_min = std::min({q[0].y(), q[1].y(), q[2].y()}), y_max = std::max({q[0].y(), q[1].y(), q[2].y()});
    if (x_max <= union_box.x0 || x_min >= union_box.x1 || y_max <= union_box.y0 || y_min >= union_box.y1) return;
    // Heights below the couch (noise on the couch itself) count as zero.
    const Eigen::Vector3f a(q[0].x(), q[0].y(), std::max(0.0f, q[0].z()));
    const Eigen::Vector3f b(q[1].x(), q[1].y(), std::max(0.0f, q[1].z()));
    const Eigen::Vector3f c(q[2].x(), q[2].y(), std::max(0.0f, q[2].z()));
    for (std::size_t r = 0; r < regions; ++r) {
      const FloatBox& box = boxes[r];
      if (x_max <= box.x0 || x_min >= box.x1 || y_max <= box.y0 || y_min >= box.y1) continue;  // outside
      if (x_min >= box.x0 && x_max <= box.x1 && y_min >= box.y0 && y_max <= box.y1) {
        // Inside: the whole triangle (the common case). Twice its area, and its height sum.
        const double area2 = std::abs(static_cast<double>((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())));
        volume6_mm3[r] += area2 * static_cast<double>(a.z() + b.z() + c.z());
        if (measured) covered2_mm2[r] += area2;
        if (disjoint) return;
        continue;
      }
      // Straddles a border of this region: exact clipping.
      const ClippedTriangle piece =
          clip_triangle_to_box(a.cast<double>(), b.cast<double>(), c.cast<double>(), geometry.regions[r]);
      volume_ml[r] += piece.volume_ml;
      if (measured) covered_mm2[r] += piece.area_mm2;
    }
  };
  // Only quads with a near pixel can reach into a region. The near pixels lie in
  // [row_min, row_max] x [col_min, col_max]; one more row and column around it (scanned).
  const int v_lo = std::max(scan_v0_, row_min - 1), v_hi = std::min(scan_v1_ - 1, row_max);
  const int c_lo = std::max(scan_u0_, col_min - 1), c_hi = std::min(scan_u1_ - 1, col_max);
  for (int v = v_lo; v <= v_hi; ++v)
    for (int u = c_lo; u <= c_hi; ++u) {
      const std::size_t i00 = cloud.index(u, v), i10 = cloud.index(u + 1, v), i01 = cloud.index(u, v + 1),
                        i11 = cloud.index(u + 1, v + 1);
      // The common case first, for both triangles at once: four vertices, no edge, the quad's
      // couch-plane bounds inside one region box (disjoint layouts). Same sums as add_triangle.
      if (disjoint && status_[i00] != kNoVertex && status_[i10] != kNoVertex && status_[i01] != kNoVertex &&
          status_[i11] != kNoVertex) {
        const float d00 = vertex_mm_[i00], d10 = vertex_mm_[i10], d01 = vertex_mm_[i01], d11 = vertex_mm_[i11];
        const float d_lo = std::min(std::min(d00, d10), std::min(d01, d11));
        const float d_hi = std::max(std::max(d00, d10), std::max(d01, d11));
        const Eigen::Vector3f& p00 = couch_points_[i00];
        const Eigen::Vector3f& p10 = couch_points_[i10];
        const Eigen::Vector3f& p01 = couch_points_[i01];
        const Eigen::Vector3f& p11 = couch_points_[i11];
        const float x_min = std::min(std::min(p00.x(), p10.x()), std::min(p01.x(), p11.x()));
        const float x_max = std::max(std::max(p00.x(), p10.x()), std::max(p01.x(), p11.x()));
        const float y_min = std::min(std::min(p00.y(), p10.y()), std::min(p01.y(), p11.y()));
        const float y_max = std::max(std::max(p00.y(), p10.y()), std::max(p01.y(), p11.y()));
        if (d_hi - d_lo <= edge) {
          if (x_max <= union_box.x0 || x_min >= union_box.x1 || y_max <= union_box.y0 || y_min >= union_box.y1) continue;
          std::size_t r = 0;
          for (; r < regions; ++r) {
            const FloatBox& box = boxes[r];
            if (x_min >= box.x0 && x_max <= box.x1 && y_min >= box.y0 && y_max <= box.y1) break;
          }
          if (r < regions) {
            const float z00 = std::max(0.0f, p00.z()), z10 = std::max(0.0f, p10.z()), z01 = std::max(0.0f, p01.z()),
                        z11 = std::max(0.0f, p11.z());
            // Triangles (00, 10, 01) and (11, 01, 10): twice their areas.
            const double a1 = std::abs(static_cast<double>((p10.x() - p00.x()) * (p01.y() - p00.y()) - (p01.x() - p00.x()) * (p10.y() - p00.y())));
            const double a2 = std::abs(static_cast<double>((p01.x() - p11.x()) * (p10.y() - p11.y()) - (p10.x() - p11.x()) * (p01.y() - p11.y())));
            volume6_mm3[r] += a1 * static_cast<double>(z00 + z10 + z01) + a2 * static_cast<double>(z11 + z01 + z10);
            if (cloud.valid[i00] && cloud.valid[i10] && cloud.valid[i01]) covered2_mm2[r] += a1;
            if (cloud.valid[i11] && cloud.valid[i01] && cloud.valid[i10]) covered2_mm2[r] += a2;
            continue;
          }
        }
      }
      add_triangle(i00, i10, i01);
      add_triangle(i11, i01, i10);
    }

  const double k_min = 1.0 / (1.0 + std::max(0.0, params_.smoothing_max_lag_frames));
  for (std::size_t r = 0; r < regions; ++r) {
    RegionSignal& sig = out[r];
    volume_ml[r] += volume6_mm3[r] / 6.0 * 1e-3;
    covered_mm2[r] += 0.5 * covered2_mm2[r];
    sig.valid_points = used[r];
    // The volume is unknown while the per-pixel model is young (it changes the surface's
    // level as it learns: about 2 s on the phantom).
    sig.volume_ml = static_cast<float>(smooth_volume_[r].update(
        frame_ > kVolumeLearningFrames ? volume_ml[r] : std::numeric_limits<double>::quiet_NaN(), k_min));
    {
      const RegionBox& box = geometry.regions[r];
      const double area_mm2 = (box.rho0_max_mm - box.rho0_min_mm) * (box.rho1_max_mm - box.rho1_min_mm);
      sig.coverage = area_mm2 > 0.0 ? static_cast<float>(std::min(1.0, covered_mm2[r] / area_mm2)) : 0.0f;
    }
    // The region's plane has the couch's orientation: the RMS distance of its points to it
    // is that of their heights about their mean.
    const double n_pts = member_count[r];
    const double h_mean = member_count[r] > 0 ? h_sum[r] / n_pts : 0.0;
    sig.fit_residual_mm = member_count[r] > 1 ? static_cast<float>(std::sqrt(std::max(0.0, h_sum2[r] / n_pts - h_mean * h_mean)))
                                              : std::numeric_limits<float>::quiet_NaN();
    if (!std::isfinite(s[r]) || used[r] == 0) {
      smooth_displacement_[r].update(std::numeric_limits<double>::quiet_NaN(), k_min);
      sig.displacement_mm = sig.distance_mm = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    last_raw_mm_[r] = s[r];
    const double displacement = smooth_displacement_[r].update(s[r], k_min);
    sig.displacement_mm = static_cast<float>(displacement);
    // The distance to the camera along the line of sight through the region's fixed centre, of
    // the region's plane: at the first frame with points at their mean height, then moved along
    // the couch normal by the displacement.
    const RegionBox& box = geometry.regions[r];
    const Eigen::Vector3d centre = geometry.frame.origin + geometry.frame.rotation.transpose() *
        Eigen::Vector3d(0.5 * (box.rho0_min_mm + box.rho0_max_mm), 0.5 * (box.rho1_min_mm + box.rho1_max_mm), 0.0);
    const Eigen::Vector3d ray = centre.normalized();
    const double up_share = -ray.dot(geometry.couch.normal);  // the camera looks down the ray
    if (!std::isfinite(reference_distance_mm_[r]) && member_count[r] > 0 && up_share > 0.1) {
      // The camera is at height -rho2 . origin above the couch; the plane at the points' mean
      // height h, displaced by the displacement since the reference.
      const double camera_height = -geometry.frame.rotation.row(2).dot(geometry.frame.origin);
      const double plane_height = h_shift[r] + h_mean - displacement;
      reference_distance_mm_[r] = (camera_height - plane_height) / up_share;
    }
    sig.distance_mm = static_cast<float>(reference_distance_mm_[r] - displacement / up_share);
  }
  if (regions > 0) have_reference_ = true;
  if (row_max >= row_min) {
    scan_v0_ = std::max(0, row_min - kScanMargin);
    scan_v1_ = std::min(h - 1, row_max + kScanMargin);
    scan_u0_ = std::max(0, col_min - kScanMargin);
    scan_u1_ = std::min(w - 1, col_max + kScanMargin);
  } else {
    scan_v1_ = -1;  // nothing near: the whole image next time
  }
}

}  // namespace respgate
