#include "core/region_signals.hpp"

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

void RegionSignalExtractor::compute(const PointCloud& cloud, const SessionGeometry& geometry,
                                    std::array<RegionSignal, kMaxRegions>& out) {
  const std::size_t n = cloud.points.size();
  couch_points_.resize(n);
  region_of_.resize(n);
  const auto regions = static_cast<std::size_t>(geometry.region_count);
  std::array<PlaneAccumulator, kMaxRegions> fits;
  std::array<double, kMaxRegions> volume_ml{};
  std::array<double, kMaxRegions> covered_mm2{};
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
  for (std::size_t r = 0; r < regions; ++r) {
    // Shift each accumulator to the region's centre for conditioning.
    const RegionBox& box = geometry.regions[r];
    const Eigen::Vector3d centre_couch(0.5 * (box.rho0_min_mm + box.rho0_max_mm), 0.5 * (box.rho1_min_mm + box.rho1_max_mm), 0.0);
    fits[r].reset(geometry.frame.origin + geometry.frame.rotation.transpose() * centre_couch);
  }

  const Eigen::Matrix3f rot = geometry.frame.rotation.cast<float>();
  const Eigen::Vector3f origin = geometry.frame.origin.cast<float>();
  const auto min_height = static_cast<float>(params_.min_height_mm);
  for (std::size_t i = 0; i < n; ++i) {
    region_of_[i] = -1;
    if (!cloud.valid[i]) continue;
    const Eigen::Vector3f q = rot * (cloud.points[i] - origin);
    couch_points_[i] = q;
    if (q.z() < min_height) continue;
    for (std::size_t r = 0; r < regions; ++r) {
      if (geometry.regions[r].contains(q.x(), q.y())) {
        if (region_of_[i] < 0) region_of_[i] = static_cast<std::int8_t>(r);
        fits[r].add(cloud.points[i]);
        if (disjoint) break;
      }
    }
  }

  // Volume: two triangles per pixel quad.
  const int w = cloud.width, h = cloud.height;
  const auto edge = static_cast<float>(params_.discontinuity_mm);
  const auto add_triangle = [&](std::size_t ia, std::size_t ib, std::size_t ic) {
    if (!cloud.valid[ia] || !cloud.valid[ib] || !cloud.valid[ic]) return;
    const std::size_t idx[3] = {ia, ib, ic};
    Eigen::Vector3f q[3] = {couch_points_[ia], couch_points_[ib], couch_points_[ic]};
    const float d[3] = {cloud.distance_mm[ia], cloud.distance_mm[ib], cloud.distance_mm[ic]};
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
          const Eigen::Vector3f moved = cloud.points[idx[k]] * (fg_distance / d[k]);
          // Keep the background's height, move only its position in the couch plane.
          const Eigen::Vector3f mq = rot * (moved - origin);
          q[k] = Eigen::Vector3f(mq.x(), mq.y(), q[k].z());
        }
    }
    // Couch-plane bounds of the triangle.
    const double x_min = std::min({q[0].x(), q[1].x(), q[2].x()}), x_max = std::max({q[0].x(), q[1].x(), q[2].x()});
    const double y_min = std::min({q[0].y(), q[1].y(), q[2].y()}), y_max = std::max({q[0].y(), q[1].y(), q[2].y()});
    if (x_max <= u0_min || x_min >= u0_max || y_max <= u1_min || y_min >= u1_max) return;
    // Heights below the couch (noise on the couch itself) count as zero.
    const Eigen::Vector3f a(q[0].x(), q[0].y(), std::max(0.0f, q[0].z()));
    const Eigen::Vector3f b(q[1].x(), q[1].y(), std::max(0.0f, q[1].z()));
    const Eigen::Vector3f c(q[2].x(), q[2].y(), std::max(0.0f, q[2].z()));
    for (std::size_t r = 0; r < regions; ++r) {
      const RegionBox& box = geometry.regions[r];
      if (x_max <= box.rho0_min_mm || x_min >= box.rho0_max_mm || y_max <= box.rho1_min_mm || y_min >= box.rho1_max_mm)
        continue;  // outside
      if (x_min >= box.rho0_min_mm && x_max <= box.rho0_max_mm && y_min >= box.rho1_min_mm && y_max <= box.rho1_max_mm) {
        // Inside: the whole triangle (the common case).
        volume_ml[r] += triangle_volume_ml(a, b, c);
        covered_mm2[r] += 0.5 * std::abs(static_cast<double>((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())));
        if (disjoint) return;
        continue;
      }
      // Straddles a border of this region: exact clipping.
      const ClippedTriangle piece = clip_triangle_to_box(a.cast<double>(), b.cast<double>(), c.cast<double>(), box);
      volume_ml[r] += piece.volume_ml;
      covered_mm2[r] += piece.area_mm2;
    }
  };
  for (int v = 0; v + 1 < h; ++v)
    for (int u = 0; u + 1 < w; ++u) {
      const std::size_t i00 = cloud.index(u, v), i10 = cloud.index(u + 1, v), i01 = cloud.index(u, v + 1),
                        i11 = cloud.index(u + 1, v + 1);
      add_triangle(i00, i10, i01);
      add_triangle(i11, i01, i10);
    }

  const bool set_reference = !have_reference_;
  for (std::size_t r = 0; r < regions; ++r) {
    RegionSignal& s = out[r];
    s.valid_points = static_cast<std::uint32_t>(fits[r].count());
    s.volume_ml = static_cast<float>(volume_ml[r]);
    {
      const RegionBox& box = geometry.regions[r];
      const double area_mm2 = (box.rho0_max_mm - box.rho0_min_mm) * (box.rho1_max_mm - box.rho1_min_mm);
      s.coverage = area_mm2 > 0.0 ? static_cast<float>(std::min(1.0, covered_mm2[r] / area_mm2)) : 0.0f;
    }
    const auto fit = fits[r].fit();
    if (!fit) {
      s.displacement_mm = std::numeric_limits<float>::quiet_NaN();
      s.fit_residual_mm = std::numeric_limits<float>::quiet_NaN();
      s.distance_mm = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    s.fit_residual_mm = static_cast<float>(fit->rms_mm);
    // The plane's distance to the camera along the line of sight through the region's fixed
    // centre: unlike the plane's offset, it does not swing when the fitted plane tilts.
    const RegionBox& box = geometry.regions[r];
    const Eigen::Vector3d centre = geometry.frame.origin + geometry.frame.rotation.transpose() *
        Eigen::Vector3d(0.5 * (box.rho0_min_mm + box.rho0_max_mm), 0.5 * (box.rho1_min_mm + box.rho1_max_mm), 0.0);
    const Eigen::Vector3d ray = centre.normalized();
    const double facing = -fit->plane.normal.dot(ray);
    if (!(facing > 0.1)) {  // plane seen edge-on: no usable distance
      s.displacement_mm = s.distance_mm = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    const double distance_mm = fit->plane.offset / facing;
    s.distance_mm = static_cast<float>(distance_mm);
    if (set_reference) reference_distance_mm_[r] = distance_mm;
    // Inhale brings the surface towards the camera: positive displacement, expressed along
    // the couch normal.
    const double up_share = -ray.dot(geometry.couch.normal);
    s.displacement_mm = static_cast<float>((reference_distance_mm_[r] - distance_mm) * up_share);
  }
  if (set_reference && regions > 0) have_reference_ = true;
}

}  // namespace respgate
