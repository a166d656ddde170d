#pragma once
// Least-squares planes: accumulate points, then solve the 3x3 covariance eigenproblem.
// The accumulator is a handful of doubles, so per-region, per-frame fits allocate nothing.
#include <optional>

#include <Eigen/Core>

namespace respgate {

// Points x with normal.dot(x) + offset == 0. normal is a unit vector oriented towards the
// camera (the origin of camera coordinates), so offset > 0 is the camera's distance to it.
struct Plane {
  Eigen::Vector3d normal{0.0, 0.0, -1.0};
  double offset = 0.0;

  [[nodiscard]] double signed_distance(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
  [[nodiscard]] double signed_distance(const Eigen::Vector3f& p) const {
    return signed_distance(Eigen::Vector3d(p.cast<double>()));
  }
};

struct PlaneFit {
  Plane plane;
  double rms_mm = 0.0;  // RMS orthogonal distance of the fitted points
  std::size_t count = 0;
};

class PlaneAccumulator {
 public:
  void add(const Eigen::Vector3f& p) {
    const Eigen::Vector3d q = p.cast<double>() - shift_;
    sum_ += q;
    sum_outer_ += q * q.transpose();
    ++count_;
  }
  // Points are accumulated relative to this shift to keep the sums well conditioned.
  void reset(const Eigen::Vector3d& shift = Eigen::Vector3d::Zero()) {
    shift_ = shift;
    sum_.setZero();
    sum_outer_.setZero();
    count_ = 0;
  }
  [[nodiscard]] std::size_t count() const { return count_; }
  [[nodiscard]] Eigen::Vector3d centroid() const { return shift_ + sum_ / static_cast<double>(count_); }
  // Needs at least 3 points that are not collinear.
  [[nodiscard]] std::optional<PlaneFit> fit() const;

 private:
  Eigen::Vector3d shift_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_outer_ = Eigen::Matrix3d::Zero();
  std::size_t count_ = 0;
};

}  // namespace respgate
