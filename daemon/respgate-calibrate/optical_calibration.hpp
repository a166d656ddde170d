#pragma once
// The optical calibration of respgate-calibrate optical: camera intrinsics and lens
// distortion (the OpenCV model of core/camera/camera_model.hpp) from checkerboard views in the
// amplitude image. OpenCV's calib3d does the work; this header keeps OpenCV's types out of
// its callers, and only respgate-calibrate links OpenCV.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "drivers/calibration/intrinsics_file.hpp"

namespace respgate {

// One amplitude image, named for the reports ("frame 17").
struct AmplitudeView {
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> amplitude;
};

struct OpticalCalibrationOptions {
  int corners_x = 9;  // inner corners of the board, along its rows
  int corners_y = 6;  //   and along its columns
  double square_mm = 30.0;
  // The amplitude image becomes 8 bits by mapping this low and high percentile to 0 and 255.
  double low_percentile = 1.0;
  double high_percentile = 99.0;
  double refine_blur_px = 1.0;  // Gaussian sigma of the copy the corners are refined on (0: none)
  // A view is an outlier when its reprojection error is above max_view_rms_px, or above
  // outlier_factor x the median of the views and above outlier_floor_px (an error that small
  // is the corner noise, whatever the median).
  double max_view_rms_px = 1.0;
  double outlier_factor = 3.0;
  double outlier_floor_px = 0.2;
  int min_views = 6;  // fewer usable views than this: no calibration
};

struct ViewReport {
  std::string name;
  bool board_found = false;
  bool used = false;     // in the final calibration
  double rms_px = -1.0;  // reprojection error in the last calibration the view was part of; -1: not calibrated
  std::string refused;   // why the view is not used; "" when it is
};

struct OpticalCalibrationResult {
  std::optional<IntrinsicsCalibration> calibration;  // nullopt: failed, see error
  std::string error;
  std::vector<ViewReport> views;  // every input view, in input order
  int rounds = 0;                 // calibrations run (outliers refused between them)
  int image_cells_covered = 0;    // of the 3x3 image cells, how many hold corners of used views
  // The used corner farthest from the principal point, and the image corner farthest from it
  // (px): beyond the first the distortion is extrapolated, not measured.
  double corner_radius_px = 0.0;
  double image_radius_px = 0.0;
};

[[nodiscard]] OpticalCalibrationResult calibrate_optics(const std::vector<AmplitudeView>& views,
                                                        const OpticalCalibrationOptions& options);

}  // namespace respgate
