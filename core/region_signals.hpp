#pragma once
// Per-region breathing signals of one frame:
//  - distance: a least-squares plane through the region's surface points; its distance to
//    the camera along the line of sight through the region's fixed centre, reported as the
//    displacement from the session reference along the couch normal (inhale positive, mm);
//  - volume: the surface triangulated over neighbouring pixels, (u,v),(u+1,v),(u,v+1) and
//    (u+1,v+1),(u,v+1),(u+1,v); each triangle's area projected on the couch plane times its
//    mean height above the couch (ml). Triangles are clipped exactly at the region borders
//    (Sutherland-Hodgman of the triangle's projection on the couch plane against each region
//    rectangle; the height is linear over a triangle, so each clipped piece contributes its area
//    times its height at its centroid): the regions' volumes add up to the volume of their
//    union, independent of where the pixels fall. Only triangles that straddle a border are
//    clipped; the others go whole to the region holding them.
//  - quality: valid points (points above min_height in the region), the plane fit's RMS
//    residual, and the coverage: share of the region's rectangle in the couch plane covered by
//    valid triangles (three valid pixels).
// Overlapping regions (custom layouts) are each computed in full: a point or a triangle
// counts for every region holding it.
// Triangles across a depth discontinuity (an occluding edge) would otherwise bridge the hidden
// space behind the edge: their background vertices are moved along their rays to the
// foreground's distance, which puts the edge half-way between the pixels, its expected place.
#include <array>
#include <cstdint>
#include <vector>

#include "core/body_geometry.hpp"
#include "core/point_cloud.hpp"

namespace respgate {

struct RegionSignal {
  float displacement_mm = 0.0f;  // NaN when the plane fit failed
  float volume_ml = 0.0f;
  std::uint32_t valid_points = 0;
  float fit_residual_mm = 0.0f;
  float distance_mm = 0.0f;      // camera to region plane along the centre line of sight
  float coverage = 0.0f;         // 0..1: share of the region's couch-plane area under valid triangles
};

struct SignalParams {
  double min_height_mm = 10.0;        // surface points lower than this belong to the couch
  double discontinuity_mm = 30.0;     // radial step between neighbours that marks an edge
};

class RegionSignalExtractor {
 public:
  explicit RegionSignalExtractor(SignalParams params = {}) : params_(params) {}
  // Computes signals for all regions of the geometry. The first call after set_geometry()
  // fixes each region's reference distance (displacement 0).
  void compute(const PointCloud& cloud, const SessionGeometry& geometry, std::array<RegionSignal, kMaxRegions>& out);
  void reset_reference() { have_reference_ = false; }
  [[nodiscard]] const SignalParams& params() const { return params_; }

 private:
  SignalParams params_;
  std::vector<Eigen::Vector3f> couch_points_;  // per pixel, couch coordinates
  std::vector<std::int8_t> region_of_;         // per pixel: region index or -1
  std::array<double, kMaxRegions> reference_distance_mm_{};
  bool have_reference_ = false;
};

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

}  // namespace respgate
