// respgate-calibrate from recorded board sessions: the phantom's boards recorded by
// respgate-sim-session, one session per board, give the same calibration file, byte for byte,
// as the calibration computed directly from the simulator on the same frames (raw phase
// records decoded as a replay decodes them; and, in process, FRAME records of the non-raw
// model). A session that is missing, truncated or of another camera size is refused by name.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/replay/session_boards.hpp"
#include "drivers/sim/sim_calibration.hpp"
#include "tests/tools/tool_run.hpp"

namespace respgate {
namespace {

using test::binary_dir;
using test::calibrate_path;
using test::read_bytes;
using test::run;
using test::temp_path;
std::string sim_session_path() { return binary_dir() + "/tests/tools/respgate-sim-session"; }

// respgate-calibrate --simulate's camera at a small size: raw phase samples, intensity bias 30.
constexpr int kWidth = 64, kHeight = 48, kFrames = 10, kBlock = 8;
SimCalibrationParams small_params(bool raw_phase) {
  SimCalibrationParams p;
  p.camera.width = kWidth;
  p.camera.height = kHeight;
  p.camera.raw_phase = raw_phase;
  p.camera.intensity_bias_mm = 30.0;
  p.frames_per_board = kFrames;
  p.build.block_size = kBlock;
  return p;
}

// One session per board of the simulator's calibration, recorded with that board's own phantom
// configuration (distance, shift, seed); the manifest lists them.
struct BoardFiles {
  std::vector<BoardSession> sessions;
  std::string manifest;
};
BoardFiles record_boards(const SimCalibrationParams& p, const std::string& name) {
  const SimBoardCaptures sim(p);
  BoardFiles files;
  files.manifest = temp_path(name + "-boards.txt");
  std::ofstream manifest(files.manifest);
  manifest << "# FILE DISTANCE_MM SHIFT_STRIPES\n";
  for (int i = 0; i < sim.count(); ++i) {
    const PhantomConfig c = sim.board_config(i);
    BoardSession s{temp_path(name + "-board" + std::to_string(i) + ".rgrec"),
                   {c.board_distance_mm, c.board_stripe_width_mm, c.board_shift_stripes}};
    std::ostringstream command;
    command << sim_session_path() << " --out " << s.path << " --board-distance-mm " << c.board_distance_mm
            << " --board-shift " << c.board_shift_stripes << " --intensity-bias-mm " << c.intensity_bias_mm
            << " --width " << c.width << " --height " << c.height << " --seed " << c.seed << " --seconds "
            << kFrames / c.frame_rate_hz << (c.raw_phase ? " --raw-phase" : "");
    std::string output;
    INFO(command.str());
    REQUIRE(run(command.str(), output) == 0);
    manifest << s.path << ' ' << s.board.distance_mm << ' ' << s.board.shift_stripes << '\n';
    files.sessions.push_back(s);
  }
  return files;
}

}  // namespace

TEST_CASE("respgate-calibrate from recorded board sessions gives the simulator's calibration, byte for byte") {
  const SimCalibrationParams p = small_params(true);
  const BoardFiles files = record_boards(p, "raw");
  REQUIRE(files.sessions.size() == 24);  // 3 distances x 8 shifts

  const std::string common = " --frames " + std::to_string(kFrames) + " --block " + std::to_string(kBlock) + " -q";
  const std::string from_sim = temp_path("from-sim.rgcal"), from_manifest = temp_path("from-manifest.rgcal"),
                    from_options = temp_path("from-options.rgcal");
  std::string output;
  REQUIRE(run(calibrate_path() + " --simulate --width " + std::to_string(kWidth) + " --height " +
                  std::to_string(kHeight) + common + " --out " + from_sim,
              output) == 0);
  INFO(output);
  REQUIRE(run(calibrate_path() + " --boards " + files.manifest + common + " --out " + from_manifest, output) == 0);
  // The same boards as --session options, each with its distance and shift.
  std::ostringstream options;
  for (const BoardSession& s : files.sessions)
    options << " --session " << s.path << " --board-distance-mm " << s.board.distance_mm << " --board-shift "
            << s.board.shift_stripes;
  REQUIRE(run(calibrate_path() + options.str() + common + " --out " + from_options, output) == 0);
  const std::string sim_bytes = read_bytes(from_sim);
  CHECK(sim_bytes.size() > 1000);
  CHECK(read_bytes(from_manifest) == sim_bytes);
  CHECK(read_bytes(from_options) == sim_bytes);

  // In process, the same: the two board captures through calibrate_from_boards.
  std::string error;
  const auto direct = calibrate_on_phantom(p, error);
  INFO(error);
  REQUIRE(direct);
  SessionBoardCaptures sessions(files.sessions);
  const auto recorded = calibrate_from_boards(sessions, p.build, p.frames_per_board, error);
  REQUIRE(recorded);
  CHECK(recorded->to_bytes() == direct->to_bytes());
  CHECK(direct->to_bytes() == std::vector<std::uint8_t>(sim_bytes.begin(), sim_bytes.end()));

  SECTION("a missing, truncated or other-sized session is refused by name, and nothing is written") {
    const std::string out = temp_path("refused.rgcal");
    const std::string first = " --session " + files.sessions[0].path + " --board-distance-mm 1000";
    const std::string missing = temp_path("no-such-board.rgrec");
    CHECK(run(calibrate_path() + first + " --session " + missing + " --board-distance-mm 1000 --out " + out, output) ==
          1);
    CHECK(output.find(missing) != std::string::npos);
    CHECK(output.find("No such file or directory") != std::string::npos);

    // Cut short inside its last record: the frames the calibration needs are all there, but
    // the session is not whole.
    const std::string truncated = temp_path("truncated-board.rgrec");
    const std::string whole = read_bytes(files.sessions[5].path);
    std::ofstream(truncated, std::ios::binary) << whole.substr(0, whole.size() - 100);
    CHECK(
        run(calibrate_path() + first + " --session " + truncated + " --board-distance-mm 1000 --frames 5 --out " + out,
            output) == 1);
    CHECK(output.find("session " + truncated + ": damaged or truncated at byte") != std::string::npos);
    // Cut short in its frames: too few of them, and why.
    std::ofstream(truncated, std::ios::binary) << whole.substr(0, whole.size() / 3);
    CHECK(
        run(calibrate_path() + first + " --session " + truncated + " --board-distance-mm 1000 --frames 10 --out " + out,
            output) == 1);
    INFO(output);
    CHECK(output.find("session " + truncated + ": ") != std::string::npos);
    CHECK(output.find(" frames, 10 are needed (--frames); damaged or truncated at byte") != std::string::npos);

    const std::string other = temp_path("other-size-board.rgrec");
    REQUIRE(run(sim_session_path() + " --out " + other + " --board-distance-mm 1000 --raw-phase --width 80 --height " +
                    std::to_string(kHeight) + " --seconds 0.5",
                output) == 0);
    CHECK(run(calibrate_path() + first + " --session " + other + " --board-distance-mm 1000 --out " + out, output) ==
          1);
    CHECK(output.find("session " + other + ": a 80x48 camera, but the first session " + files.sessions[0].path +
                      " is 64x48") != std::string::npos);
    CHECK(!std::ifstream(out).good());
    std::remove(truncated.c_str());
    std::remove(other.c_str());
  }
  for (const BoardSession& s : files.sessions) std::remove(s.path.c_str());
  for (const std::string& f : {from_sim, from_manifest, from_options, files.manifest}) std::remove(f.c_str());
}

TEST_CASE("a calibration from sessions of depth and amplitude frames equals the simulator's on the same frames") {
  const SimCalibrationParams p = small_params(false);
  const BoardFiles files = record_boards(p, "frames");
  std::string error;
  const auto direct = calibrate_on_phantom(p, error);
  INFO(error);
  REQUIRE(direct);
  SessionBoardCaptures sessions(files.sessions);
  const auto recorded = calibrate_from_boards(sessions, p.build, p.frames_per_board, error);
  REQUIRE(recorded);
  CHECK(recorded->to_bytes() == direct->to_bytes());
  for (const BoardSession& s : files.sessions) std::remove(s.path.c_str());
  std::remove(files.manifest.c_str());
}

}  // namespace respgate
