#pragma once
// Per-region breathing signals of one frame:
//  - distance: a least-squares plane through the region's surface points; its distance to
//    the camera along the line of sight through the region's fixed centre, reported as the
//    displacement from the session reference along the couch normal (inhale positive, mm);
//  - volume: the surface triangulated over neighbouring pixels, (u,v),(u+1,v),(u,v+1) and
//    (u+1,v+1),(u,v+1),(u+1,v); each triangle's area projected on the couch plane times its
//    mean height above the couch (ml). A triangle belongs to the region holding its centroid.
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

// Volume (ml) of the triangle mesh between the surface and the couch plane, for triangles
// whose centroid lies in the region (exposed for tests and tools).
double triangle_volume_ml(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c);

}  // namespace respgate
