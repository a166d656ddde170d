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
#include <vector>

#include <Eigen/Core>

#include "core/plane_fit.hpp"
#include "core/point_cloud.hpp"

namespace respgate {

inline constexpr int kMaxRegions = 16;
inline constexpr std::size_t kRegionNameCapacity = 32;

// Where the patient's head lies in the image (fixed by the room's set-up).
enum class HeadDirection { kImageTop, kImageBottom, kImageLeft, kImageRight };

struct CouchFrame {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // rows: rho0, rho1, rho2 in camera coordinates
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();       // camera coordinates

  [[nodiscard]] Eigen::Vector3d to_couch(const Eigen::Vector3d& p) const { return rotation * (p - origin); }
  [[nodiscard]] Eigen::Vector3f to_couch(const Eigen::Vector3f& p) const {
    return (rotation.cast<float>() * (p - origin.cast<float>()));
  }
};

struct RegionBox {
  std::array<char, kRegionNameCapacity> name{};
  double rho0_min_mm = 0, rho0_max_mm = 0, rho1_min_mm = 0, rho1_max_mm = 0;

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
};

struct SegmentationParams {
  double min_height_mm = 30.0;    // points higher than this above the couch are the patient
  double max_height_mm = 600.0;   // and lower than this (stray reflections, the gantry)
  std::size_t min_patient_points = 500;
  double torso_profile_share = 0.6;  // torso: cross-section at least this share of the widest
  double profile_bin_mm = 10.0;
  HeadDirection head = HeadDirection::kImageTop;
};

enum class SegmentationResult { kOk, kNoPatient };

class BodySegmenter {
 public:
  explicit BodySegmenter(SegmentationParams params = {}) : params_(params) {}
  // Segments the patient above the couch, finds the body axes, and splits the upper body
  // into two equal halves along rho0: thorax (head side) and abdomen.
  SegmentationResult establish(const PointCloud& cloud, const Plane& couch, SessionGeometry& out);
  [[nodiscard]] const SegmentationParams& params() const { return params_; }

 private:
  SegmentationParams params_;
  std::vector<Eigen::Vector3d> patient_;  // couch-plane coordinates before the PCA
  std::vector<Eigen::Vector2i> pixels_;
  std::vector<double> scratch_;
  std::vector<double> profile_;
};

}  // namespace respgate
