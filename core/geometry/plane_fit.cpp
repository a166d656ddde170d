#include "core/geometry/plane_fit.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace respgate {

std::optional<PlaneFit> PlaneAccumulator::fit() const {
  if (count_ < 3) return std::nullopt;
  const double n = static_cast<double>(count_);
  const Eigen::Vector3d mean = sum_ / n;
  const Eigen::Matrix3d cov = sum_outer_ / n - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  if (eig.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
  if (!(ev(1) > 1e-9)) return std::nullopt;      // collinear or a single point
  PlaneFit out;
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  const Eigen::Vector3d c = shift_ + mean;
  if (normal.dot(c) > 0.0) normal = -normal;  // towards the camera at the origin
  out.plane.normal = normal;
  out.plane.offset = -normal.dot(c);
  out.rms_mm = std::sqrt(std::max(0.0, ev(0)));
  out.count = count_;
  return out;
}

}  // namespace respgate
