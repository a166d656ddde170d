// respgate-calibrate: builds the distance calibration file (core/tof/distance_calibration.hpp)
// that respgated loads with pipeline.calibration_file, and (subcommand optical) the camera
// intrinsics file (drivers/calibration/intrinsics_file.hpp) from checkerboard views.
//
//   respgate-calibrate --simulate --out FILE [--frames N] [--intensity-bias-mm S] ...
//   respgate-calibrate optical --session FILE [--frames SEQ ...] --out FILE [--board 9x6] [--square-mm 30]
//
// --simulate captures the boards from the simulated phantom: a plane of 8 grey-level stripes
// perpendicular to the optical axis at 1.0, 1.2 and 1.4 m, each distance with the stripes
// shifted through 8 positions so that every pixel sees every grey level, raw phase samples
// decoded by core, with the phantom's intensity bias on. Board captures from recorded session
// files cannot be read yet: the session format has no board metadata (grey level per pixel,
// board distance) that a calibration needs.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include "daemon/common/cli_checks.hpp"
#include "daemon/respgate-calibrate/optical_command.hpp"
#include "drivers/calibration/calibration_file.hpp"

#include "drivers/sim/sim_calibration.hpp"

using namespace respgate;

int main(int argc, char** argv) {
  CLI::App app{
      "Build a respgate distance calibration (offset LUT per pixel block, intensity and distance, plus a per-pixel "
      "offset) from board captures.\n"
      "Today the captures come from the simulated phantom (--simulate); board captures from recorded session files "
      "cannot be read yet."};
  bool simulate = false;
  std::string out_path;
  SimCalibrationParams p;
  p.camera.raw_phase = true;
  p.camera.intensity_bias_mm = 30.0;
  p.frames_per_board = 60;
  bool quiet = false;
  app.add_flag("--simulate", simulate, "Capture the boards from the simulated phantom (the only source for now)");
  app.add_option("-o,--out", out_path, "Calibration file to write (required without a subcommand)");
  app.add_option("--frames", p.frames_per_board, "Frames averaged per board position")
      ->check(respgate::cli::Finite)
      ->check(CLI::Range(1, 10000));
  app.add_option("--distances-mm", p.distances_mm, "Board distances along the optical axis, mm")
      ->check(respgate::cli::Finite)
      ->check(CLI::Range(300.0, 5000.0))
      ->capture_default_str();
  app.add_option("--block", p.build.block_size, "Pixel block size of the LUT")
      ->check(respgate::cli::Finite)
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--intensity-bias-mm", p.camera.intensity_bias_mm,
                 "Simulated intensity bias scale (sim.intensity_bias_mm of the daemon must match)")
      ->check(respgate::cli::Finite)
      ->check(CLI::Range(0.0, 200.0))
      ->capture_default_str();
  app.add_option("--width", p.camera.width, "Simulated camera width (sim.width)")
      ->check(respgate::cli::Finite)
      ->check(CLI::Range(32, 1024))
      ->capture_default_str();
  app.add_option("--height", p.camera.height, "Simulated camera height (sim.height)")
      ->check(respgate::cli::Finite)
      ->check(CLI::Range(32, 1024))
      ->capture_default_str();
  app.add_option("--noise-mm", p.camera.noise_mm_at_ref, "Simulated depth noise (sim.noise_mm)")
      ->check(respgate::cli::Finite)
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  app.add_option("--seed", p.camera.seed, "Simulation seed")->check(respgate::cli::Finite)->capture_default_str();
  app.add_flag("-q,--quiet", quiet, "No progress and no report");
  OpticalArgs optical;
  CLI::App* optical_cmd = add_optical_command(app, optical);
  app.require_subcommand(0, 1);
  CLI11_PARSE(app, argc, argv);

  if (optical_cmd->parsed()) return run_optical(optical);
  if (out_path.empty()) {
    std::cerr << "respgate-calibrate: --out is required\n";
    return 64;  // EX_USAGE
  }
  if (!simulate) {
    std::cerr << "respgate-calibrate: only --simulate is available; board captures from recorded session files cannot "
                 "be read yet\n";
    return 64;  // EX_USAGE
  }
  std::string error;
  const auto progress = [&](int done, int total) {
    if (!quiet) std::fprintf(stderr, "\rboards captured: %d/%d", done, total);
  };
  std::optional<DistanceCalibration> cal;
  try {
    cal = calibrate_on_phantom(p, error, progress);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!quiet) std::fputc('\n', stderr);
  if (!cal) {
    std::cerr << "respgate-calibrate: calibration failed: " << error << "\n";
    return 1;
  }
  if (!save_distance_calibration(*cal, out_path, error)) {
    std::cerr << "respgate-calibrate: " << out_path << ": " << error << "\n";
    return 1;
  }
  if (!quiet) {
    std::printf("wrote %s: %dx%d pixels, %dx%d blocks of %d, %d grey levels x %d distances\n", out_path.c_str(),
                cal->width(), cal->height(), cal->blocks_x(), cal->blocks_y(), cal->block_size(), cal->levels(),
                cal->layers());
    for (const double d : {1100.0, 1300.0}) {
      const BoardErrorStats a = measure_board(p.camera, d, 0.5, 60, nullptr);
      const BoardErrorStats b = measure_board(p.camera, d, 0.5, 60, &*cal);
      std::printf(
          "check board at %.0f mm: mean |bias| %.2f -> %.2f mm, mean signed %.2f -> %.2f mm, plane RMS %.2f -> %.2f "
          "mm\n",
          d, a.mean_abs_bias_mm, b.mean_abs_bias_mm, a.mean_signed_error_mm, b.mean_signed_error_mm, a.plane_rms_mm,
          b.plane_rms_mm);
    }
  }
  return 0;
}
