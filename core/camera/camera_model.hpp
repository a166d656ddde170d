#pragma once
// Pinhole camera with the OpenCV distortion model (radial k1..k3, tangential p1, p2).
#include <Eigen/Core>

namespace respgate {

struct CameraIntrinsics {
  int width = 200;
  int height = 200;
  double fx = 275.0, fy = 275.0;  // focal lengths, pixels
  double cx = 99.5, cy = 99.5;    // principal point, pixels
  double k1 = 0.0, k2 = 0.0, k3 = 0.0;
  double p1 = 0.0, p2 = 0.0;

  // Field by field (the daemon's configuration compares whole configurations).
  bool operator==(const CameraIntrinsics&) const = default;

  // Normalised undistorted image coordinates -> distorted normalised coordinates.
  [[nodiscard]] Eigen::Vector2d distort(const Eigen::Vector2d& xn) const;
  // Inverse of distort() by fixed-point iteration (as OpenCV's undistortPoints).
  [[nodiscard]] Eigen::Vector2d undistort(const Eigen::Vector2d& xd) const;
  // A 3-D point in camera coordinates (z forward, x right, y down) -> pixel (u, v).
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p) const;
  // Pixel -> unit ray in camera coordinates.
  [[nodiscard]] Eigen::Vector3d unproject(const Eigen::Vector2d& px) const;

  // Square sensor with the given horizontal field of view (degrees), centred principal point.
  static CameraIntrinsics with_fov(int width, int height, double hfov_deg);
};

// The camera model of the image binned factor x factor (core/filters/binning.hpp): pixel
// centres at integer coordinates, so binned pixel u covers camera pixels factor u ..
// factor u + factor - 1, centred at factor u + (factor - 1) / 2. Distortion acts on normalised
// coordinates and stays as it is.
[[nodiscard]] CameraIntrinsics binned_intrinsics(const CameraIntrinsics& camera, int factor);

}  // namespace respgate
