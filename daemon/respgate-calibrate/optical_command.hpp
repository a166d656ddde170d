#pragma once
// respgate-calibrate optical: the subcommand's options and its run.
#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "daemon/respgate-calibrate/optical_calibration.hpp"

namespace respgate {

struct OpticalArgs {
  std::string session_path;
  std::vector<std::uint64_t> frames;  // empty: every frame of the session
  std::string out_path;
  std::string board = "9x6";  // inner corners, COLSxROWS
  OpticalCalibrationOptions options;
  bool quiet = false;
};

CLI::App* add_optical_command(CLI::App& app, OpticalArgs& args);
// The process exit code: 0 written, 1 calibration failed or the file not written, 64 bad usage.
int run_optical(OpticalArgs& args);

}  // namespace respgate
