#pragma once
// Checkerboard views for the optical calibration (respgate-calibrate optical): a flat board
// with a printed checkerboard at any pose in front of the simulated camera, seen in the
// amplitude image. A rendering path of its own: it shares the phantom's amplitude model
// (kAmplitudeScale * albedo * cos(incidence) / (d / 1 m)^2, noise sigma sqrt(a)) but none of
// SimPhantom's state or random draws, so the phantom's frames do not change because of it.
//
// Board coordinates (mm): origin at the first inner corner, x along the rows of inner corners
// (corners_x of them), y along the columns (corners_y), z = 0 on the board, the board's
// normal -z (towards a camera that sees it front on). The pattern's squares: square (i, j),
// i = floor(x / square_mm) + 1, j = floor(y / square_mm) + 1, is black when i + j is even,
// for i in [0, corners_x], j in [0, corners_y]; a white margin of margin_mm surrounds them.
// Behind and around the board: a dark wall at background_distance_mm (camera z).
//
// Each pixel is the mean of supersampling^2 sub-pixel samples (ray through the sample's pixel
// position, through the camera's distortion, met with the board plane), placed as rooks that do
// not attack each other (each in its own sub-row and sub-column): square edges are anti-aliased
// to 1 / supersampling^2 of a pixel, so corners can be found to sub-pixel accuracy.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/camera/camera_model.hpp"
#include "core/camera/frame.hpp"

namespace respgate {

struct CheckerboardSpec {
  int corners_x = 9;  // inner corners along the board's x axis
  int corners_y = 6;  // inner corners along the board's y axis
  double square_mm = 30.0;
  double margin_mm = 8.0;  // white border beyond the outer squares (the board finder needs one)
  double black_albedo = 0.08;
  double white_albedo = 0.92;

  // The inner corners in board coordinates (mm, z = 0), row by row (x fastest), as OpenCV's
  // findChessboardCorners orders them for a board seen upright.
  [[nodiscard]] std::vector<Eigen::Vector3d> corner_points_mm() const;
};

struct CheckerboardCamera {
  CameraIntrinsics intrinsics;  // the true optics, distortion included
  int supersampling = 4;        // supersampling^2 sub-pixel samples per pixel
  double background_albedo = 0.10;
  double background_distance_mm = 3000.0;
  double noise_mm_at_ref = 6.0;  // depth noise at the phantom's reference amplitude, as PhantomConfig's
  float depth_unit_mm = 0.25f;
  std::uint64_t seed = 1;
};

// Board pose: board coordinates (mm) -> camera coordinates (mm).
struct CheckerboardPose {
  Eigen::Isometry3d board_to_camera = Eigen::Isometry3d::Identity();

  // The board's centre at centre_mm (camera coordinates), tilted by tilt_x_deg about the
  // camera x axis, tilt_y_deg about the camera y axis and turned by roll_deg about the
  // optical axis (applied in that order: roll first).
  static CheckerboardPose looking_at(const CheckerboardSpec& board, const Eigen::Vector3d& centre_mm, double tilt_x_deg,
                                     double tilt_y_deg, double roll_deg);
};

// One amplitude (and radial distance) image of the board; frame.seq = view_seq. The noise is a
// pure function of (camera.seed, view_seq).
[[nodiscard]] Frame render_checkerboard(const CheckerboardSpec& board, const CheckerboardPose& pose,
                                        const CheckerboardCamera& camera, std::uint64_t view_seq);

// Where the inner corners appear in the image (pixels, distortion included), in
// corner_points_mm() order: the ground truth of a view.
[[nodiscard]] std::vector<Eigen::Vector2d> checkerboard_corners_px(const CheckerboardSpec& board,
                                                                   const CheckerboardPose& pose,
                                                                   const CameraIntrinsics& intrinsics);

// A calibration set of `count` board poses, as a physicist would take them: the board at nine
// image positions (centre, edges, corners) in turn, at three distances (the board's corner grid
// about 55 % of the image width at the middle one), tilted up to +-35 degrees about both axes
// and rolled a little; in the image corners smaller (30 %), upright and tilted at most 21 degrees,
// to reach deep into the corner. Every pose keeps the whole board, margin included, inside the
// image.
// Deterministic: the same arguments give the same poses.
[[nodiscard]] std::vector<CheckerboardPose> checkerboard_view_poses(const CheckerboardSpec& board,
                                                                    const CameraIntrinsics& intrinsics, int count);

}  // namespace respgate
