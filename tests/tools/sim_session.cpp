// respgate-sim-session: writes a session file (.rgrec) of the simulated phantom, as fast as
// it renders, with the phantom's ground truth (TRUTH records). Frame times are the session's
// own (seq x frame period), so the file replays at the recorded breathing rate.
//   respgate-sim-session --out FILE [--seconds S] [--width W] [--height H] [--seed N] [--raw-phase]
//                        [--thorax-mm A] [--abdomen-mm A]   (0 and 0: a static phantom)
//   respgate-sim-session --out FILE --board-distance-mm D [--board-shift K] [--intensity-bias-mm S] [--raw-phase] ...
//     the phantom's striped calibration board (scene "board") instead of the patient: input for
//     respgate-calibrate --session, the board at D mm shifted by K stripes.
//   respgate-sim-session --out FILE --checkerboard-views N [--square-mm S] [--width W] [--height H] [--seed N]
//     N views of a 9x6 checkerboard at varied poses (drivers/sim/sim_checkerboard.hpp) through the
//     phantom's camera, whose intrinsics the header carries: input for respgate-calibrate optical.
// Used by the replay, recording and soak tests, and to make QA sessions for commissioning.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "core/camera/camera_model.hpp"
#include "core/recording/recording_writer.hpp"
#include "drivers/sim/sim_checkerboard.hpp"
#include "drivers/sim/sim_phantom.hpp"

namespace {

// The checkerboard views as frames 1..N of a session with the phantom's camera.
int write_checkerboard_session(const std::string& out_path, const respgate::PhantomConfig& cfg, int views,
                               double square_mm) {
  using namespace respgate;
  const SimPhantom sim(cfg);
  CheckerboardSpec board;
  board.square_mm = square_mm;
  CheckerboardCamera camera;
  camera.intrinsics = sim.intrinsics();
  camera.seed = cfg.seed;
  recording::SessionHeader header;
  header.created_utc = "2026-01-01T00:00:00Z";  // fixed: equal arguments give equal files
  header.room_id = "sim";
  header.source.kind = "sim";
  header.source.model = sim.describe() + ", checkerboard views";
  header.source.notes = "respgate-sim-session --checkerboard-views";
  header.camera = sim.intrinsics();
  header.depth_unit_mm = camera.depth_unit_mm;
  header.frame_rate_hz = 1.0;
  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  recording::Bytes bytes;
  std::string error;
  if (!recording::append_file_header(bytes, header, error)) {
    std::cerr << "respgate-sim-session: the checkerboard session's header cannot be written: " << error << '\n';
    return 1;
  }
  const std::vector<CheckerboardPose> poses = checkerboard_view_poses(board, camera.intrinsics, views);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    Frame frame = render_checkerboard(board, poses[i], camera, i + 1);
    frame.capture_ns = static_cast<std::int64_t>(i + 1) * 1'000'000'000;
    if (!recording::append_frame(bytes, frame, error)) {
      std::cerr << "respgate-sim-session: checkerboard view " << i << " cannot be written: " << error << '\n';
      return 1;
    }
  }
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::cerr << "respgate-sim-session: writing " << out_path << " failed\n";
    return 1;
  }
  std::fprintf(stderr, "wrote %d checkerboard views (%dx%d) to %s\n", views, cfg.width, cfg.height, out_path.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"respgate-sim-session: a session file of the simulated breathing phantom"};
  std::string out_path;
  double seconds = 30.0;
  int width = 200, height = 200;
  std::uint64_t seed = 1;
  bool raw_phase = false;
  const respgate::PhantomConfig defaults;
  double thorax_mm = defaults.thorax_amplitude_mm, abdomen_mm = defaults.abdomen_amplitude_mm;
  app.add_option("--out", out_path, "Session file to write")->required();
  app.add_option("--thorax-mm", thorax_mm, "Breathing amplitude of the thorax (0: still)")
      ->check(CLI::Range(0.0, 40.0));
  app.add_option("--abdomen-mm", abdomen_mm, "Breathing amplitude of the abdomen (0: still)")
      ->check(CLI::Range(0.0, 40.0));
  app.add_option("--seconds", seconds, "Session length")->check(CLI::Range(0.1, 86400.0));
  app.add_option("--width", width, "Camera width, pixels")->check(CLI::Range(32, 1024));
  app.add_option("--height", height, "Camera height, pixels")->check(CLI::Range(32, 1024));
  app.add_option("--seed", seed, "Noise seed");
  app.add_flag("--raw-phase", raw_phase, "Record the raw correlation samples (RAW_PHASE) instead of frames");
  double board_distance_mm = 0.0, board_shift = 0.0, intensity_bias_mm = defaults.intensity_bias_mm;
  app.add_option(
         "--board-distance-mm", board_distance_mm,
         "Instead of the patient: the striped calibration board at this distance (respgate-calibrate --session)")
      ->check(CLI::Range(300.0, 5000.0));
  app.add_option("--board-shift", board_shift, "The board's stripes shifted by this many stripe widths")
      ->check(CLI::Range(-1000.0, 1000.0));
  app.add_option("--intensity-bias-mm", intensity_bias_mm,
                 "Scale of the simulated intensity-related distance error (respgate-calibrate --simulate uses 30)")
      ->check(CLI::Range(0.0, 200.0));
  int checkerboard_views = 0;
  double square_mm = 30.0;
  app.add_option("--checkerboard-views", checkerboard_views,
                 "Instead of the patient: this many views of a 9x6 checkerboard (respgate-calibrate optical)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--square-mm", square_mm, "Checkerboard square size, mm")->check(CLI::Range(5.0, 200.0));
  CLI11_PARSE(app, argc, argv);

  using namespace respgate;
  PhantomConfig cfg;
  cfg.width = width;
  cfg.height = height;
  cfg.seed = seed;
  cfg.realtime_pacing = false;
  cfg.raw_phase = raw_phase;
  cfg.thorax_amplitude_mm = thorax_mm;
  cfg.abdomen_amplitude_mm = abdomen_mm;
  cfg.intensity_bias_mm = intensity_bias_mm;
  if (board_distance_mm > 0.0) {
    cfg.scene = "board";
    cfg.board_distance_mm = board_distance_mm;
    cfg.board_shift_stripes = board_shift;
  }
  if (checkerboard_views > 0) return write_checkerboard_session(out_path, cfg, checkerboard_views, square_mm);
  SimPhantom sim(cfg);

  recording::SessionHeader header;
  header.created_utc = "2026-01-01T00:00:00Z";  // fixed: equal arguments give equal files
  header.room_id = "sim";
  header.source.kind = "sim";
  header.source.model = sim.describe();
  header.source.notes = "respgate-sim-session";
  header.camera = sim.intrinsics();
  header.depth_unit_mm = sim.depth_unit_mm();
  header.frame_rate_hz = sim.frame_rate_hz();
  header.truth_channels = sim.truth_channels();
  if (raw_phase) header.modulation_hz = cfg.modulation_hz;

  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  if (!out) {
    std::cerr << "respgate-sim-session: cannot write " << out_path << '\n';
    return 1;
  }
  recording::Bytes bytes;
  std::string error;
  if (!recording::append_file_header(bytes, header, error)) {
    std::cerr << "respgate-sim-session: the phantom's session header cannot be written: " << error << '\n';
    return 1;
  }
  const auto period_ns = static_cast<std::int64_t>(1e9 / sim.frame_rate_hz());
  const auto frames = static_cast<std::uint64_t>(seconds * sim.frame_rate_hz());
  Frame frame;
  frame.resize(width, height);
  for (std::uint64_t i = 0; i < frames; ++i) {
    if (sim.read(frame, std::chrono::seconds(1)) != ReadStatus::kFrame) {
      std::cerr << "respgate-sim-session: the phantom failed at frame " << i << '\n';
      return 1;
    }
    frame.capture_ns = static_cast<std::int64_t>(frame.seq) * period_ns;  // session time, not render time
    bool written = false;
    if (raw_phase) {
      RawPhaseFrame raw = *sim.last_raw_phase();
      raw.capture_ns = frame.capture_ns;
      written = recording::append_raw_phase(bytes, raw, error);
    } else {
      written = recording::append_frame(bytes, frame, error);
    }
    if (!written || !recording::append_truth(bytes, frame, error)) {
      std::cerr << "respgate-sim-session: frame " << i << " cannot be written: " << error << '\n';
      return 1;
    }
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    bytes.clear();
  }
  out.close();
  if (!out) {
    std::cerr << "respgate-sim-session: writing " << out_path << " failed\n";
    return 1;
  }
  std::fprintf(stderr, "wrote %llu frames (%.1f s at %.0f Hz, %dx%d) to %s\n", static_cast<unsigned long long>(frames),
               static_cast<double>(frames) / sim.frame_rate_hz(), sim.frame_rate_hz(), width, height, out_path.c_str());
  return 0;
}
