#pragma once
// How far apart two camera models are, in pixels over the image: for judging an optical
// calibration against a known camera (the simulator's) or against the one it replaces.
#include "core/camera/camera_model.hpp"

namespace respgate {

struct ModelDifference {
  // Max over the grid of |p - b.project(a.unproject(p))|: where b sees the ray a assigns to p.
  double max_ray_px = 0.0;
  // Max over the grid of the difference of the distortions' displacements, each model's own:
  // displacement(p) = p - (pixel of the undistorted point, same focal lengths and centre).
  double max_distortion_px = 0.0;
};

// Over a grid of pixel centres every step_px (the image's last row and column included),
// both models of a's image size; with within_radius_px > 0 only the grid points that close to
// a's principal point (where calibration views had corners, say).
[[nodiscard]] ModelDifference model_difference(const CameraIntrinsics& a, const CameraIntrinsics& b, int step_px = 4,
                                               double within_radius_px = 0.0);

}  // namespace respgate
