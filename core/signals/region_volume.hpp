#pragma once
// The regions' volumes over a triangulated surface (see region_signals.hpp, "volume"): each
// triangle's area projected on the couch plane times its mean height above the couch, whole
// for the region holding it, clipped exactly (Sutherland-Hodgman) where it straddles a border;
// occluding edges (a depth step between the vertices) are closed half-way.
#include <array>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "core/scene/body_geometry.hpp"
#include "core/signals/pixel_model.hpp"

namespace respgate {

// Volume (ml) between a triangle (couch coordinates, z = height) and the couch plane:
// its area projected on the couch plane times its mean height (exposed for tests and tools).
double triangle_volume_ml(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c);

// The part of a triangle's prism inside a region's rectangle (exact clipping).
struct ClippedTriangle {
  double area_mm2 = 0.0;  // projected on the couch plane
  double volume_ml = 0.0;
};
ClippedTriangle clip_triangle_to_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                     const RegionBox& box);

// The regions' rectangles in the couch plane, in float for the quick tests (a border rounded
// by less than a micrometre; straddling triangles are clipped in double at the exact borders).
struct FloatBox {
  float x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  [[nodiscard]] bool misses(float x_min, float x_max, float y_min, float y_max) const {
    return x_max <= x0 || x_min >= x1 || y_max <= y0 || y_min >= y1;
  }
  [[nodiscard]] bool holds(float x_min, float x_max, float y_min, float y_max) const {
    return x_min >= x0 && x_max <= x1 && y_min >= y0 && y_max <= y1;
  }
};
struct RegionBoxes {
  std::size_t count = 0;
  std::array<FloatBox, kMaxRegions> boxes{};
  FloatBox union_box;  // of all regions
  // Disjoint regions (halves, grids, most custom layouts): a point or a whole triangle belongs
  // to one region at most, so a search stops at the first.
  bool disjoint = true;
  const std::array<RegionBox, kMaxRegions>* exact = nullptr;  // the geometry's boxes
};
RegionBoxes boxes_of(const SessionGeometry& geometry);

// Which vertex a pixel gives the mesh.
enum VertexStatus : std::uint8_t {
  kNoVertex = 0,  // invalid and without a model: no triangles
  kMeasured = 1,  // its measured point
  kModel = 2,     // its model point (reference + local displacement)
};

// The surface of one frame, per pixel (image order).
struct MeshView {
  const Eigen::Vector3f* couch_points = nullptr;   // the vertex, couch coordinates
  const float* vertex_mm = nullptr;                // its radial distance
  const std::uint8_t* status = nullptr;            // VertexStatus
  const std::uint8_t* measured = nullptr;          // 1: the pixel was measured this frame (coverage)
  const Eigen::Vector3f* camera_points = nullptr;  // the measured points (camera coordinates)
  const PixelModel* models = nullptr;              // the model vertices' rays
  Eigen::Matrix3f rotation;                        // camera to couch coordinates: rotation (p - origin)
  Eigen::Vector3f origin;
  float edge_mm = 30.0f;  // a radial step between a triangle's vertices that marks an occluding edge
};

struct VolumeSums {
  std::array<double, kMaxRegions> volume_ml{}, volume6_mm3{};     // clipped pieces; whole triangles, 6 x their volume
  std::array<double, kMaxRegions> covered_mm2{}, covered2_mm2{};  // clipped; whole, twice their area
  [[nodiscard]] double volume_ml_of(std::size_t r) const { return volume_ml[r] + volume6_mm3[r] / 6.0 * 1e-3; }
  [[nodiscard]] double covered_mm2_of(std::size_t r) const { return covered_mm2[r] + 0.5 * covered2_mm2[r]; }
};

// Adds the triangle of pixels ia, ib, ic to the regions holding it.
void add_triangle(const MeshView& mesh, const RegionBoxes& layout, std::size_t ia, std::size_t ib, std::size_t ic,
                  VolumeSums& sums);
// Adds the two triangles of the pixel quad with top-left pixel i00 (row stride width):
// (00, 10, 01) and (11, 01, 10).
void add_quad(const MeshView& mesh, const RegionBoxes& layout, std::size_t i00, std::size_t width, VolumeSums& sums);
// Adds the quads with top-left pixel in rows v0..v1 and columns u0..u1 (inclusive).
void add_quads(const MeshView& mesh, const RegionBoxes& layout, int v0, int v1, int u0, int u1, std::size_t width,
               VolumeSums& sums);

}  // namespace respgate
