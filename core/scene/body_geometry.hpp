#pragma once
// Couch coordinates, patient segmentation, body axes and the regions, fixed for a session.
//
// Couch coordinates (mm): rho2 is the couch normal (up, towards the camera), origin on the
// couch plane under the patient's centroid; rho0 is the body's long axis (principal axis of
// the patient points in the couch plane, a Karhunen-Loeve transform), signed towards the
// head; rho1 = rho2 x rho0 across the body. Regions are boxes in (rho0, rho1): once chosen
// they do not move with the breathing surface.
#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/plane_fit.hpp"
#include "core/geometry/point_cloud.hpp"

namespace respgate {

inline constexpr int kMaxRegions = 16;
inline constexpr std::size_t kRegionNameCapacity = 32;

// Where the patient's head lies in the image (fixed by the room's set-up).
// kAuto: found from the body's shape (see BodySegmenter::establish).
enum class HeadDirection { kAuto, kImageTop, kImageBottom, kImageLeft, kImageRight };

struct CouchFrame {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // rows: rho0, rho1, rho2 in camera coordinates
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();        // camera coordinates

  [[nodiscard]] Eigen::Vector3d to_couch(const Eigen::Vector3d& p) const { return rotation * (p - origin); }
  [[nodiscard]] Eigen::Vector3f to_couch(const Eigen::Vector3f& p) const {
    return (rotation.cast<float>() * (p - origin.cast<float>()));
  }
};

struct RegionBox {
  std::array<char, kRegionNameCapacity> name{};
  double rho0_min_mm = 0, rho0_max_mm = 0, rho1_min_mm = 0, rho1_max_mm = 0;
  // Share (0..1) of the box's rho0 extent on the feet-side half of the torso: the weight of
  // the region in the abdominal energy of the breathing analysis (abdomen 1, thorax 0).
  double abdominal_share = 0.0;

  [[nodiscard]] bool contains(double rho0, double rho1) const {
    return rho0 >= rho0_min_mm && rho0 < rho0_max_mm && rho1 >= rho1_min_mm && rho1 < rho1_max_mm;
  }
  [[nodiscard]] std::string name_str() const { return std::string(name.data()); }
  void set_name(const std::string& n);
};

struct SessionGeometry {
  Plane couch;
  CouchFrame frame;
  std::array<RegionBox, kMaxRegions> regions{};
  int region_count = 0;
  std::size_t patient_points = 0;
  double torso_length_mm = 0, torso_width_mm = 0;
  // The torso box the regions are laid out in (couch coordinates, mm; width with margins).
  double torso_rho0_min_mm = 0, torso_rho0_max_mm = 0, torso_rho1_min_mm = 0, torso_rho1_max_mm = 0;
  // How the head end was found: from the body's shape, or the configured (fallback) direction.
  bool head_found_automatically = false;

  // Index of the region with this name, or -1.
  [[nodiscard]] int region_index(const char* name) const;
};

// How the torso is divided into regions (fixed in couch coordinates once established).
//  - kHalves: two equal halves along rho0, "thorax" (head side) then "abdomen";
//  - kGrid: grid_rows x grid_cols equal cells; row 0 at the head end, column 0 at the torso's
//    rho1_min side; named "r<row>c<col>" and ordered row by row from the head (body order);
//  - kCustom: the boxes of `custom`, in their order.
enum class RegionLayoutKind { kHalves, kGrid, kCustom };

// A configured region, in body coordinates relative to the torso:
//   along: from the torso's head end towards the feet; across: along rho1.
//   kFraction: along in [0, 1] of the torso length (0 head end, 1 feet end), across in [0, 1]
//              of the torso width (0 the rho1_min side, 1 the rho1_max side);
//   kMillimetres: along in mm from the torso's head end towards the feet, across in mm from
//              the torso's midline along rho1 (negative: the rho1_min side).
// rho1 = up x rho0: for a supine patient, head first, it points to the patient's right.
enum class RegionUnit { kFraction, kMillimetres };
struct CustomRegion {
  std::string name;
  RegionUnit unit = RegionUnit::kFraction;
  double along_min = 0, along_max = 1, across_min = 0, across_max = 1;

  bool operator==(const CustomRegion&) const = default;
};

struct RegionLayout {
  RegionLayoutKind kind = RegionLayoutKind::kHalves;
  int grid_rows = 2, grid_cols = 1;
  std::vector<CustomRegion> custom;

  bool operator==(const RegionLayout&) const = default;
};

// The region names a layout gives, in session order (known before any frame).
std::vector<std::string> layout_region_names(const RegionLayout& layout);
// Empty when the layout is usable, otherwise what is wrong with it.
std::string validate_layout(const RegionLayout& layout);

struct SegmentationParams {
  double min_height_mm = 30.0;   // points higher than this above the couch are the patient
  double max_height_mm = 600.0;  // and lower than this (stray reflections, the gantry)
  std::size_t min_patient_points = 500;
  double torso_profile_share = 0.6;  // torso: cross-section at least this share of the widest
  double profile_bin_mm = 10.0;
  HeadDirection head = HeadDirection::kAuto;
  HeadDirection head_fallback = HeadDirection::kImageTop;  // when kAuto cannot tell
  double head_probe_mm = 150.0;                            // kAuto: how far beyond each torso end to look
  double narrow_share = 0.5;  // kAuto: a continuation narrower than this share of the torso is the neck
  RegionLayout layout;

  bool operator==(const SegmentationParams&) const = default;
};

enum class SegmentationResult { kOk, kNoPatient };

class BodySegmenter {
 public:
  explicit BodySegmenter(SegmentationParams params = {}) : params_(params) {}
  // Segments the patient above the couch, finds the body axes and the torso, and lays the
  // regions of params().layout out over the torso (two halves, thorax then abdomen, by default).
  SegmentationResult establish(const PointCloud& cloud, const Plane& couch, SessionGeometry& out);
  [[nodiscard]] const SegmentationParams& params() const { return params_; }

 private:
  SegmentationParams params_;
  std::vector<Eigen::Vector3d> patient_;  // couch-plane coordinates before the PCA
  std::vector<Eigen::Vector2i> pixels_;
  std::vector<double> scratch_;
  std::vector<double> profile_;
  std::vector<double> spacing_;  // point_spacing_mm()'s scratch
  static constexpr double kMinRowsPerBin = 1.8, kRowsPerWideBin = 3.0;
  static constexpr double kNeighbourMaxMm = 50.0;  // farther: the next row or another body part
  double point_spacing_mm();
  std::vector<double> along_;  // position of each patient point along the body axis

  // [lo, hi) of the torso along the axis, given each point's position on it.
  std::pair<double, double> torso_run(double r0_min, double r0_max, const std::vector<double>& along);
  // +1: the head is towards +axis, -1: towards -axis, 0: the shape cannot tell.
  int head_side_along(const Eigen::Vector2d& mean, const Eigen::Vector2d& axis);
  // The points between min_height_mm and max_height_mm above the couch, in patient_ (in-plane
  // basis e1, e2 from on_plane; height) and pixels_.
  void collect_patient_points(const PointCloud& cloud, const Plane& couch, const Eigen::Vector3d& e1,
                              const Eigen::Vector3d& e2, const Eigen::Vector3d& on_plane);
  // The body's long axis in (e1, e2) (Karhunen-Loeve transform of the in-plane positions),
  // signed towards the head; mean: the points' in-plane mean.
  Eigen::Vector2d head_axis(Eigen::Vector2d& mean, SessionGeometry& out);
  // The torso box along and across the body axis (patient_ in body coordinates); false when
  // too few points lie in it.
  bool torso_extent(SessionGeometry& out);
};

}  // namespace respgate
