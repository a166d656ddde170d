#include "core/signals/region_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace respgate {

double triangle_volume_ml(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  // Couch coordinates: x, y in the couch plane, z the height above it.
  const double area_mm2 =
      0.5 * std::abs(static_cast<double>((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())));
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
    // A half-plane holding every vertex leaves the polygon as it is (the common case: a
    // triangle crosses one border of the rectangle, seldom two).
    bool all_in = true;
    for (int i = 0; i < n && all_in; ++i) all_in = (keep_above ? in[i][axis] - limit : limit - in[i][axis]) >= 0.0;
    if (all_in) return;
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

RegionBoxes boxes_of(const SessionGeometry& geometry) {
  RegionBoxes layout;
  layout.count = static_cast<std::size_t>(geometry.region_count);
  layout.exact = &geometry.regions;
  double u0_min = std::numeric_limits<double>::infinity(), u0_max = -u0_min, u1_min = u0_min, u1_max = -u0_min;
  for (std::size_t r = 0; r < layout.count; ++r) {
    const RegionBox& a = geometry.regions[r];
    u0_min = std::min(u0_min, a.rho0_min_mm);
    u0_max = std::max(u0_max, a.rho0_max_mm);
    u1_min = std::min(u1_min, a.rho1_min_mm);
    u1_max = std::max(u1_max, a.rho1_max_mm);
    for (std::size_t k = 0; k < r; ++k) {
      const RegionBox& b = geometry.regions[k];
      if (a.rho0_min_mm < b.rho0_max_mm && b.rho0_min_mm < a.rho0_max_mm && a.rho1_min_mm < b.rho1_max_mm &&
          b.rho1_min_mm < a.rho1_max_mm)
        layout.disjoint = false;
    }
    layout.boxes[r] = {static_cast<float>(a.rho0_min_mm), static_cast<float>(a.rho0_max_mm),
                       static_cast<float>(a.rho1_min_mm), static_cast<float>(a.rho1_max_mm)};
  }
  layout.union_box = {static_cast<float>(u0_min), static_cast<float>(u0_max), static_cast<float>(u1_min),
                      static_cast<float>(u1_max)};
  return layout;
}

namespace {

Eigen::Vector3f camera_point(const MeshView& mesh, std::size_t i) {
  return mesh.status[i] == kMeasured ? mesh.camera_points[i]
                                     : Eigen::Vector3f(mesh.models[i].ray() * mesh.vertex_mm[i]);
}

// Occluding edge: the background vertices (farther than an edge step from the nearest one)
// move along their rays to the foreground's mean distance, keeping their height: the edge
// then lies half-way between the pixels, its expected place, instead of bridging the hidden
// space behind it.
void close_occluding_edge(const MeshView& mesh, const std::size_t (&idx)[3], const float (&d)[3], float d_near,
                          Eigen::Vector3f (&q)[3]) {
  float fg_sum = 0.0f;
  int fg = 0;
  for (float dk : d)
    if (dk - d_near <= mesh.edge_mm) {
      fg_sum += dk;
      ++fg;
    }
  const float fg_distance = fg_sum / static_cast<float>(fg);
  for (int k = 0; k < 3; ++k)
    if (d[k] - d_near > mesh.edge_mm) {
      const Eigen::Vector3f moved = camera_point(mesh, idx[k]) * (fg_distance / d[k]);
      const Eigen::Vector3f mq = mesh.rotation * (moved - mesh.origin);
      q[k] = Eigen::Vector3f(mq.x(), mq.y(), q[k].z());
    }
}

// Twice the projected area of a triangle (couch coordinates).
double twice_area_mm2(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  return std::abs(static_cast<double>((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())));
}

}  // namespace

void add_triangle(const MeshView& mesh, const RegionBoxes& layout, std::size_t ia, std::size_t ib, std::size_t ic,
                  VolumeSums& sums) {
  if (mesh.status[ia] == kNoVertex || mesh.status[ib] == kNoVertex || mesh.status[ic] == kNoVertex) return;
  const bool measured = mesh.measured[ia] && mesh.measured[ib] && mesh.measured[ic];
  const std::size_t idx[3] = {ia, ib, ic};
  Eigen::Vector3f q[3] = {mesh.couch_points[ia], mesh.couch_points[ib], mesh.couch_points[ic]};
  const float d[3] = {mesh.vertex_mm[ia], mesh.vertex_mm[ib], mesh.vertex_mm[ic]};
  const float d_near = std::min({d[0], d[1], d[2]});
  if (std::max({d[0], d[1], d[2]}) - d_near > mesh.edge_mm) close_occluding_edge(mesh, idx, d, d_near, q);
  // Couch-plane bounds of the triangle.
  const float x_min = std::min({q[0].x(), q[1].x(), q[2].x()}), x_max = std::max({q[0].x(), q[1].x(), q[2].x()});
  const float y_min = std::min({q[0].y(), q[1].y(), q[2].y()}), y_max = std::max({q[0].y(), q[1].y(), q[2].y()});
  if (layout.union_box.misses(x_min, x_max, y_min, y_max)) return;
  // Heights below the couch (noise on the couch itself) count as zero.
  const Eigen::Vector3f a(q[0].x(), q[0].y(), std::max(0.0f, q[0].z()));
  const Eigen::Vector3f b(q[1].x(), q[1].y(), std::max(0.0f, q[1].z()));
  const Eigen::Vector3f c(q[2].x(), q[2].y(), std::max(0.0f, q[2].z()));
  for (std::size_t r = 0; r < layout.count; ++r) {
    const FloatBox& box = layout.boxes[r];
    if (box.misses(x_min, x_max, y_min, y_max)) continue;
    if (box.holds(x_min, x_max, y_min, y_max)) {
      // Inside: the whole triangle (the common case). Twice its area, and its height sum.
      const double area2 = twice_area_mm2(a, b, c);
      sums.volume6_mm3[r] += area2 * static_cast<double>(a.z() + b.z() + c.z());
      if (measured) sums.covered2_mm2[r] += area2;
      if (layout.disjoint) return;
      continue;
    }
    // Straddles a border of this region: exact clipping.
    const ClippedTriangle piece =
        clip_triangle_to_box(a.cast<double>(), b.cast<double>(), c.cast<double>(), (*layout.exact)[r]);
    sums.volume_ml[r] += piece.volume_ml;
    if (measured) sums.covered_mm2[r] += piece.area_mm2;
  }
}

// Inline in add_quads: the per-quad call would cost as much as the common case itself.
inline void add_quad_inline(const MeshView& mesh, const RegionBoxes& layout, std::size_t i00, std::size_t width,
                            VolumeSums& sums) {
  const std::size_t i10 = i00 + 1, i01 = i00 + width, i11 = i01 + 1;
  // The common case first, for both triangles at once: four vertices, no edge, the quad's
  // couch-plane bounds inside one region box (disjoint layouts). Same sums as add_triangle.
  const std::uint8_t* st = mesh.status;
  if (layout.disjoint && st[i00] != kNoVertex && st[i10] != kNoVertex && st[i01] != kNoVertex && st[i11] != kNoVertex) {
    const float d00 = mesh.vertex_mm[i00], d10 = mesh.vertex_mm[i10], d01 = mesh.vertex_mm[i01],
                d11 = mesh.vertex_mm[i11];
    const float d_lo = std::min(std::min(d00, d10), std::min(d01, d11));
    const float d_hi = std::max(std::max(d00, d10), std::max(d01, d11));
    const Eigen::Vector3f& p00 = mesh.couch_points[i00];
    const Eigen::Vector3f& p10 = mesh.couch_points[i10];
    const Eigen::Vector3f& p01 = mesh.couch_points[i01];
    const Eigen::Vector3f& p11 = mesh.couch_points[i11];
    const float x_min = std::min(std::min(p00.x(), p10.x()), std::min(p01.x(), p11.x()));
    const float x_max = std::max(std::max(p00.x(), p10.x()), std::max(p01.x(), p11.x()));
    const float y_min = std::min(std::min(p00.y(), p10.y()), std::min(p01.y(), p11.y()));
    const float y_max = std::max(std::max(p00.y(), p10.y()), std::max(p01.y(), p11.y()));
    if (d_hi - d_lo <= mesh.edge_mm) {
      if (layout.union_box.misses(x_min, x_max, y_min, y_max)) return;
      std::size_t r = 0;
      while (r < layout.count && !layout.boxes[r].holds(x_min, x_max, y_min, y_max)) ++r;
      if (r < layout.count) {
        const float z00 = std::max(0.0f, p00.z()), z10 = std::max(0.0f, p10.z()), z01 = std::max(0.0f, p01.z()),
                    z11 = std::max(0.0f, p11.z());
        // Triangles (00, 10, 01) and (11, 01, 10): twice their areas.
        const double a1 = twice_area_mm2(p00, p10, p01);
        const double a2 = twice_area_mm2(p11, p01, p10);
        sums.volume6_mm3[r] += a1 * static_cast<double>(z00 + z10 + z01) + a2 * static_cast<double>(z11 + z01 + z10);
        const std::uint8_t* ok = mesh.measured;
        if (ok[i00] && ok[i10] && ok[i01]) sums.covered2_mm2[r] += a1;
        if (ok[i11] && ok[i01] && ok[i10]) sums.covered2_mm2[r] += a2;
        return;
      }
    }
  }
  add_triangle(mesh, layout, i00, i10, i01, sums);
  add_triangle(mesh, layout, i11, i01, i10, sums);
}

void add_quad(const MeshView& mesh, const RegionBoxes& layout, std::size_t i00, std::size_t width, VolumeSums& sums) {
  add_quad_inline(mesh, layout, i00, width, sums);
}

void add_quads(const MeshView& mesh, const RegionBoxes& layout, int v0, int v1, int u0, int u1, std::size_t width,
               VolumeSums& sums) {
  for (int v = v0; v <= v1; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * width;
    for (int u = u0; u <= u1; ++u) add_quad_inline(mesh, layout, row + static_cast<std::size_t>(u), width, sums);
  }
}

}  // namespace respgate
