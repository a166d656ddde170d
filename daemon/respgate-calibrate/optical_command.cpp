#include "daemon/respgate-calibrate/optical_command.hpp"

#include <cstdio>
#include <iostream>
#include <set>

#include "core/camera/model_difference.hpp"
#include "daemon/common/cli_checks.hpp"
#include "daemon/common/exit_codes.hpp"
#include "daemon/respgate-calibrate/session_views.hpp"

namespace respgate {
namespace {

// "9x6" -> 9, 6; false for anything else.
bool parse_board(const std::string& text, int& cols, int& rows) {
  char x = 0;
  char rest = 0;
  return std::sscanf(text.c_str(), "%d%c%d%c", &cols, &x, &rows, &rest) == 3 && (x == 'x' || x == 'X') && cols >= 2 &&
         rows >= 2 && cols <= 64 && rows <= 64;
}

void print_intrinsics(const char* label, const CameraIntrinsics& k) {
  std::printf("%s %dx%d: fx %.3f fy %.3f cx %.3f cy %.3f px; k1 %.5f k2 %.5f k3 %.5f p1 %.6f p2 %.6f\n", label, k.width,
              k.height, k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.k3, k.p1, k.p2);
}

void print_views(const OpticalCalibrationResult& r) {
  for (const ViewReport& v : r.views) {
    if (v.used)
      std::printf("  %-12s used      reprojection error %.3f px\n", v.name.c_str(), v.rms_px);
    else
      std::printf("  %-12s REFUSED   %s\n", v.name.c_str(), v.refused.c_str());
  }
}

}  // namespace

CLI::App* add_optical_command(CLI::App& app, OpticalArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "optical",
      "Camera intrinsics and lens distortion (fx, fy, cx, cy, k1, k2, k3, p1, p2) from checkerboard views in the "
      "amplitude images of a recorded session; writes the camera intrinsics file");
  cmd->add_option("--session", a.session_path, "Session file (.rgrec) holding the views")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--frames", a.frames, "Frame numbers (seq) of the views; default: every frame of the session");
  cmd->add_option("-o,--out", a.out_path, "Camera intrinsics file to write (JSON)")->required();
  cmd->add_option("--board", a.board, "Inner corners of the checkerboard, COLSxROWS")->capture_default_str();
  cmd->add_option("--square-mm", a.options.square_mm, "Side of one square, mm")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(1.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--max-view-rms-px", a.options.max_view_rms_px, "A view with a larger reprojection error is refused")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--outlier-factor", a.options.outlier_factor,
                  "A view whose reprojection error is above this times the median (and above 0.2 px) is refused")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(1.0, 100.0))
      ->capture_default_str();
  cmd->add_option("--min-views", a.options.min_views, "Fewer usable views than this: no calibration")
      ->check(respgate::cli::InRange(3, 1000))
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", a.quiet, "Only errors");
  return cmd;
}

int run_optical(OpticalArgs& a) {
  if (!parse_board(a.board, a.options.corners_x, a.options.corners_y)) {
    std::cerr << "respgate-calibrate optical: --board \"" << a.board
              << "\" is not COLSxROWS inner corners (2..64 each), e.g. 9x6\n";
    return exit_code::kUsage;
  }
  std::string error;
  const std::set<std::uint64_t> frames(a.frames.begin(), a.frames.end());
  const auto session = read_session_views(a.session_path, frames, error);
  if (!session) {
    std::cerr << "respgate-calibrate optical: " << error << "\n";
    return exit_code::kRefused;
  }
  const OpticalCalibrationResult r = calibrate_optics(session->views, a.options);
  if (!a.quiet) print_views(r);
  if (!r.calibration) {
    std::cerr << "respgate-calibrate optical: calibration failed: " << r.error << "\n";
    return exit_code::kRefused;
  }
  const IntrinsicsCalibration& cal = *r.calibration;
  if (!save_intrinsics_calibration(cal, a.out_path, error)) {
    std::cerr << "respgate-calibrate optical: " << a.out_path << ": " << error << "\n";
    return exit_code::kRefused;
  }
  if (a.quiet) return exit_code::kSuccess;
  std::printf("views: %zu used of %zu, %d calibration round(s), overall reprojection error %.3f px\n",
              cal.views_used.size(), r.views.size(), r.rounds, cal.rms_px);
  std::printf("image coverage: corners in %d of the 3x3 image cells%s\n", r.image_cells_covered,
              r.image_cells_covered < 9 ? " (take views with the board in the uncovered corners)" : "");
  std::printf("corners seen up to %.1f px from the principal point, the image corners are %.1f px away (%.0f %%)%s\n",
              r.corner_radius_px, r.image_radius_px, 100.0 * r.corner_radius_px / r.image_radius_px,
              r.corner_radius_px < 0.9 * r.image_radius_px ? ": beyond it the distortion is extrapolated" : "");
  print_intrinsics("calibrated", cal.camera);
  print_intrinsics("session header", session->header_camera);
  if (session->header_camera.width == cal.camera.width && session->header_camera.height == cal.camera.height) {
    const ModelDifference all = model_difference(session->header_camera, cal.camera);
    const ModelDifference seen = model_difference(session->header_camera, cal.camera, 4, r.corner_radius_px);
    std::printf(
        "against the session header's model: distortion differs by up to %.3f px where corners were seen, %.3f px "
        "over the whole image; rays by up to %.3f px, %.3f px\n",
        seen.max_distortion_px, all.max_distortion_px, seen.max_ray_px, all.max_ray_px);
  }
  std::printf("wrote %s\n", a.out_path.c_str());
  return exit_code::kSuccess;
}

}  // namespace respgate
