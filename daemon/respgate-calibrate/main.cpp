// respgate-calibrate: builds the distance calibration file (core/tof/distance_calibration.hpp)
// that respgated loads with pipeline.calibration_file, and (subcommand optical) the camera
// intrinsics file (drivers/calibration/intrinsics_file.hpp) from checkerboard views.
//
//   respgate-calibrate --simulate --out FILE [--frames N] [--intensity-bias-mm S] ...
//   respgate-calibrate --session FILE --board-distance-mm D [--board-shift K] ... --out FILE [--frames N]
//   respgate-calibrate --boards MANIFEST --out FILE [--frames N]
//   respgate-calibrate optical --session FILE [--frames SEQ ...] --out FILE [--board 9x6] [--square-mm 30]
//
// The boards are striped boards of 8 grey levels perpendicular to the optical axis
// (core/tof: StripedBoard), each distance with the stripes shifted through 8 positions so that
// every pixel sees every grey level. --simulate captures them from the simulated phantom (at
// 1.0, 1.2 and 1.4 m, raw phase samples decoded by core, with the phantom's intensity bias on).
// --session (repeated, one per board, each with its --board-distance-mm and --board-shift) or a
// manifest (--boards) takes them from recorded session files of a camera: the session's
// frames, or its raw phase records decoded as a replay decodes them, and the grey level of
// each pixel from the board's description and the session header's camera model. Both go
// through the same code (drivers/calibration/board_captures.hpp): the same frames give the same
// file.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include "daemon/common/cli_checks.hpp"
#include "daemon/common/exit_codes.hpp"
#include "daemon/common/tool_cli.hpp"
#include "daemon/respgate-calibrate/optical_command.hpp"
#include "drivers/calibration/calibration_file.hpp"
#include "drivers/replay/session_boards.hpp"
#include "drivers/sim/sim_calibration.hpp"

using namespace respgate;

namespace {

using exit_code::kRefused;
using exit_code::kUsage;

// A manifest line: FILE DISTANCE_MM [SHIFT_STRIPES]; '#' starts a comment. A relative FILE is
// relative to the manifest's folder. false, with error naming the line, on a malformed line.
bool read_manifest(const std::string& path, double stripe_width_mm, std::vector<BoardSession>& out,
                   std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = path + ": cannot open";
    return false;
  }
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    line = line.substr(0, line.find('#'));
    std::istringstream fields(line);
    BoardSession s;
    s.board.stripe_width_mm = stripe_width_mm;
    std::string file, rest;
    if (!(fields >> file)) continue;  // blank or comment
    const bool distance_ok = static_cast<bool>(fields >> s.board.distance_mm);
    if (distance_ok && !(fields >> s.board.shift_stripes)) {
      s.board.shift_stripes = 0.0;
      fields.clear();
    }
    if (!distance_ok || (fields >> rest) || !(s.board.distance_mm >= 300.0 && s.board.distance_mm <= 5000.0) ||
        !(std::abs(s.board.shift_stripes) <= 1000.0)) {
      error = path + ":" + std::to_string(number) +
              ": expected FILE DISTANCE_MM [SHIFT_STRIPES], a distance in 300..5000 mm and a shift within +-1000";
      return false;
    }
    s.path = std::filesystem::path(file).is_absolute() || folder.empty() ? file : (folder / file).string();
    out.push_back(std::move(s));
  }
  if (out.empty()) {
    error = path + ": no boards";
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Build a respgate distance calibration (offset LUT per pixel block, intensity and distance, plus a per-pixel "
      "offset) from board captures: from the simulated phantom (--simulate) or from recorded session files of a "
      "camera, one per board (--session with --board-distance-mm and --board-shift, or --boards MANIFEST)."};
  bool simulate = false;
  std::string out_path;
  SimCalibrationParams p;
  p.camera.raw_phase = true;
  p.camera.intensity_bias_mm = 30.0;
  p.frames_per_board = 60;
  bool quiet = false;
  std::vector<std::string> sessions;
  std::vector<double> board_distances_mm, board_shifts;
  std::string manifest;
  double stripe_width_mm = PhantomConfig{}.board_stripe_width_mm;
  app.add_flag("--simulate", simulate, "Capture the boards from the simulated phantom");
  app.add_option("--session", sessions,
                 "A recorded session (.rgrec) of one board; repeated, once per board, each with its "
                 "--board-distance-mm (and --board-shift)");
  app.add_option("--board-distance-mm", board_distances_mm,
                 "The board's distance along the optical axis, mm, once per --session, in their order")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(300.0, 5000.0));
  app.add_option("--board-shift", board_shifts,
                 "The board's stripe shift, in stripe widths, once per --session (all absent: 0)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(-1000.0, 1000.0));
  app.add_option("--boards", manifest,
                 "A manifest of board sessions instead of --session: one line each, FILE DISTANCE_MM "
                 "[SHIFT_STRIPES] ('#' comments; a relative FILE is relative to the manifest)");
  app.add_option("--stripe-width-mm", stripe_width_mm, "Width of one grey-level stripe of the recorded boards, mm")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(5.0, 2000.0))
      ->capture_default_str();
  app.add_option("-o,--out", out_path, "Calibration file to write (required without a subcommand)");
  app.add_option("--frames", p.frames_per_board,
                 "Frames averaged per board position (a session: its first N; fewer refuse it)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(1, 10000));
  app.add_option("--distances-mm", p.distances_mm, "Board distances along the optical axis, mm")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(300.0, 5000.0))
      ->capture_default_str();
  app.add_option("--block", p.build.block_size, "Pixel block size of the LUT")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(1, 256))
      ->capture_default_str();
  app.add_option("--intensity-bias-mm", p.camera.intensity_bias_mm,
                 "Simulated intensity bias scale (sim.intensity_bias_mm of the daemon must match)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(0.0, 200.0))
      ->capture_default_str();
  app.add_option("--width", p.camera.width, "Simulated camera width (sim.width)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(32, 1024))
      ->capture_default_str();
  app.add_option("--height", p.camera.height, "Simulated camera height (sim.height)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(32, 1024))
      ->capture_default_str();
  app.add_option("--noise-mm", p.camera.noise_mm_at_ref, "Simulated depth noise (sim.noise_mm)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(0.0, 50.0))
      ->capture_default_str();
  app.add_option("--seed", p.camera.seed, "Simulation seed")->check(respgate::cli::Finite)->capture_default_str();
  app.add_flag("-q,--quiet", quiet, "No progress and no report");
  OpticalArgs optical;
  CLI::App* optical_cmd = add_optical_command(app, optical);
  app.require_subcommand(0, 1);
  respgate::cli::add_tool_conventions(app, "respgate-calibrate");
  if (const int exit_status = respgate::cli::parse_command_line(app, argc, argv); exit_status >= 0) return exit_status;

  if (optical_cmd->parsed()) return run_optical(optical);
  if (out_path.empty()) {
    std::cerr << "respgate-calibrate: --out is required\n";
    return kUsage;
  }
  const bool from_sessions = !sessions.empty() || !manifest.empty();
  if (simulate == from_sessions) {
    std::cerr << "respgate-calibrate: give the boards' source: --simulate, or recorded sessions (--session ... or "
                 "--boards MANIFEST)\n";
    return kUsage;
  }
  std::unique_ptr<BoardCaptures> boards;
  if (from_sessions) {
    for (const char* sim_only :
         {"--distances-mm", "--intensity-bias-mm", "--width", "--height", "--noise-mm", "--seed"})
      if (app.count(sim_only) > 0) {
        std::cerr << "respgate-calibrate: " << sim_only
                  << " is for --simulate; a recorded session's camera is the session's\n";
        return kUsage;
      }
    std::vector<BoardSession> list;
    if (!manifest.empty() && !sessions.empty()) {
      std::cerr << "respgate-calibrate: --boards or --session, not both\n";
      return kUsage;
    }
    if (!manifest.empty()) {
      if (std::string error; !read_manifest(manifest, stripe_width_mm, list, error)) {
        std::cerr << "respgate-calibrate: " << error << "\n";
        return kRefused;  // an input file, not the command line
      }
    } else {
      if (board_distances_mm.size() != sessions.size() ||
          (!board_shifts.empty() && board_shifts.size() != sessions.size())) {
        std::cerr << "respgate-calibrate: " << sessions.size() << " --session, " << board_distances_mm.size()
                  << " --board-distance-mm and " << board_shifts.size()
                  << " --board-shift: one distance (and one shift, or none at all) per session\n";
        return kUsage;
      }
      for (std::size_t i = 0; i < sessions.size(); ++i)
        list.push_back(
            {sessions[i], {board_distances_mm[i], stripe_width_mm, board_shifts.empty() ? 0.0 : board_shifts[i]}});
    }
    try {
      boards = std::make_unique<SessionBoardCaptures>(std::move(list));
    } catch (const std::exception& e) {
      std::cerr << "respgate-calibrate: " << e.what() << "\n";
      return kRefused;
    }
  }
  std::string error;
  const auto progress = [&](int done, int total) {
    if (!quiet) std::fprintf(stderr, "\rboards captured: %d/%d", done, total);
  };
  std::optional<DistanceCalibration> cal;
  try {
    cal = boards ? calibrate_from_boards(*boards, p.build, p.frames_per_board, error, progress)
                 : calibrate_on_phantom(p, error, progress);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (!quiet) std::fputc('\n', stderr);
  if (!cal) {
    std::cerr << "respgate-calibrate: calibration failed: " << error << "\n";
    return kRefused;
  }
  if (!save_distance_calibration(*cal, out_path, error)) {
    std::cerr << "respgate-calibrate: " << out_path << ": " << error << "\n";
    return kRefused;
  }
  if (!quiet) {
    std::printf("wrote %s: %dx%d pixels, %dx%d blocks of %d, %d grey levels x %d distances\n", out_path.c_str(),
                cal->width(), cal->height(), cal->blocks_x(), cal->blocks_y(), cal->block_size(), cal->levels(),
                cal->layers());
    // The check boards exist only in the simulation (their truth is known there).
    for (const double d : simulate ? std::vector<double>{1100.0, 1300.0} : std::vector<double>{}) {
      const BoardErrorStats a = measure_board(p.camera, d, 0.5, 60, nullptr);
      const BoardErrorStats b = measure_board(p.camera, d, 0.5, 60, &*cal);
      std::printf(
          "check board at %.0f mm: mean |bias| %.2f -> %.2f mm, mean signed %.2f -> %.2f mm, plane RMS %.2f -> %.2f "
          "mm\n",
          d, a.mean_abs_bias_mm, b.mean_abs_bias_mm, a.mean_signed_error_mm, b.mean_signed_error_mm, a.plane_rms_mm,
          b.plane_rms_mm);
    }
  }
  return exit_code::kSuccess;
}
