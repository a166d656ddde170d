// Configuration: every key has a documented default, and a wrong key or value is refused
// with a message naming it, both by the parser and by the respgated binary (exit code 78).
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/recording/recording_writer.hpp"
#include "core/tof/distance_calibration.hpp"
#include "daemon/respgated/config.hpp"
#include "daemon/respgated/daemon.hpp"
#include "daemon_process.hpp"
#include "drivers/calibration/calibration_file.hpp"
#include "drivers/calibration/intrinsics_file.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {
std::string first_error(const std::string& toml) {
  const ConfigResult r = parse_config(toml, "test.toml");
  return r.ok() ? std::string("accepted") : r.errors.front().key + ": " + r.errors.front().message;
}

// respgated and respgatectl replay, each on the session with this configuration: refused at
// start with exit 78 and the expected message, nothing started.
void check_replay_refused(const std::string& config, const std::string& session, const std::string& expected,
                          const std::string& log_name) {
  SECTION("respgated") {
    test::ChildProcess p(
        {test::respgated_path(), "--config", config, "--replay", session, "--replay-fast", "--skip-duplicate-check"},
        {}, test::temp_path(log_name + ".log"));
    REQUIRE(p.started());
    CHECK(p.wait_exit(std::chrono::seconds(20)) == 78);
    const std::string log = p.log();
    INFO(log);
    CHECK(log.find(expected) != std::string::npos);
    CHECK(log.find("configuration refused, nothing started") != std::string::npos);
    CHECK(log.find("fatal") == std::string::npos);
  }
  SECTION("respgatectl replay") {
    test::ChildProcess p({test::respgatectl_path(), "replay", session, "--config", config}, {},
                         test::temp_path("ctl-" + log_name + ".log"));
    REQUIRE(p.started());
    CHECK(p.wait_exit(std::chrono::seconds(20)) == 78);
    const std::string log = p.log();
    INFO(log);
    CHECK(log.find(expected) != std::string::npos);
  }
}

// A distance calibration file for width x height pixels (a neutral table).
std::string write_calibration(const std::string& name, int width, int height) {
  const std::string path = test::temp_path(name);
  std::string error;
  REQUIRE(save_distance_calibration(DistanceCalibration(width, height, 8, 2, 1), path, error));
  return path;
}

// An intrinsics file (respgate-calibrate optical's) for width x height pixels: the simulator's
// optics with its focal length scaled by fx_scale and a distortion of its own, so that every
// field differs from the simulator's.
CameraIntrinsics calibrated_camera(int width, int height, double fx_scale) {
  PhantomConfig sim;
  sim.width = width;
  sim.height = height;
  CameraIntrinsics k = SimPhantom(sim).intrinsics();
  k.fx *= fx_scale;
  k.fy *= fx_scale * 1.001;
  k.cx += 0.75;
  k.cy -= 0.5;
  k.k1 = -0.07;
  k.k2 = 0.02;
  k.k3 = -0.003;
  k.p1 = 0.0004;
  k.p2 = -0.0002;
  return k;
}
std::string write_intrinsics(const std::string& name, const CameraIntrinsics& camera) {
  const std::string path = test::temp_path(name);
  IntrinsicsCalibration cal;
  cal.camera = camera;
  cal.rms_px = 0.05;
  cal.views_used = {"frame 1"};
  std::string error;
  REQUIRE(save_intrinsics_calibration(cal, path, error));
  return path;
}
std::string intrinsics_config(const std::string& file, const std::string& more = "") {
  return "[camera]\nintrinsics_file = \"" + file + "\"\n" + more;
}

// A session file of a width x height camera: the header and a few frames.
std::string write_session(const std::string& name, int width, int height) {
  recording::SessionHeader header;
  header.camera = CameraIntrinsics::with_fov(width, height, 60.0);
  recording::Bytes bytes;
  std::string error;
  REQUIRE(recording::append_file_header(bytes, header, error));
  Frame frame;
  frame.resize(width, height);
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    frame.seq = seq;
    frame.capture_ns = static_cast<std::int64_t>(seq) * 50'000'000;
    REQUIRE(recording::append_frame(bytes, frame, error));
  }
  const std::string path = test::temp_path(name);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}
// A source with the camera model it is given, and no frames.
class CameraOnlySource final : public FrameSource {
 public:
  explicit CameraOnlySource(const CameraIntrinsics& camera) : camera_(camera) {}
  [[nodiscard]] const CameraIntrinsics& intrinsics() const override { return camera_; }
  [[nodiscard]] double frame_rate_hz() const override { return 20.0; }
  [[nodiscard]] float depth_unit_mm() const override { return 0.25f; }
  [[nodiscard]] const std::vector<std::string>& truth_channels() const override { return channels_; }
  [[nodiscard]] std::string describe() const override { return "test camera"; }
  ReadStatus read(Frame&, std::chrono::nanoseconds) override { return ReadStatus::kEnd; }

 private:
  CameraIntrinsics camera_;
  std::vector<std::string> channels_;
};
}  // namespace

TEST_CASE("config: the empty file gives the documented defaults") {
  const ConfigResult r = parse_config("", "empty");
  REQUIRE(r.ok());
  CHECK(r.config.room_id == "room1");
  CHECK(r.config.source_kind == SourceKind::kSim);
  CHECK_FALSE(r.config.arm_at_start);
  CHECK(r.config.pipeline.gate.region_index == 1);  // abdomen
}

TEST_CASE("config: every key's documented default is the struct's default") {
  const std::vector<std::string> differ = keys_whose_default_differs();
  std::string list;
  for (const auto& k : differ) list += k + " ";
  INFO("keys whose table default differs from the struct initialiser: " << list);
  CHECK(differ.empty());
  CHECK(config_key_count() > 100);  // every key of the table was compared
}

TEST_CASE("config: the printed defaults parse back, and every key is documented") {
  const std::string text = default_config_toml();
  const ConfigResult r = parse_config(text, "defaults");
  INFO(r.describe_errors("defaults"));
  REQUIRE(r.ok());
  CHECK(r.config.pipeline.gate.window_lower == DaemonConfig{}.pipeline.gate.window_lower);
  CHECK(r.config.sim.rate_bpm == DaemonConfig{}.sim.rate_bpm);
  // Each key line is preceded by its comment.
  std::size_t keys = 0, docs = 0;
  std::string line, previous;
  std::istringstream in(text);
  while (std::getline(in, line)) {
    if (line.find(" = ") != std::string::npos && line[0] != '#') {
      ++keys;
      if (previous.rfind("# ", 0) == 0) ++docs;
    }
    previous = line;
  }
  CHECK(keys > 20);
  CHECK(docs == keys);
}

TEST_CASE("config: errors name the key and say what is wrong") {
  CHECK(first_error("[gate]\nwindw_upper = 2.0\n").rfind("gate.windw_upper: unknown key", 0) == 0);
  CHECK(first_error("[gate]\nwindow_upper = \"high\"\n") == "gate.window_upper: expected a number, got a string");
  CHECK(first_error("[gate]\nwindow_upper = nan\n").rfind("gate.window_upper: expected a finite number", 0) == 0);
  CHECK(first_error("[sim]\nrate_bpm = 90.0\n") == "sim.rate_bpm: value 90 is outside [3, 30]");
  CHECK(first_error("[gate]\nregion = \"pelvis\"\n").rfind("gate.region: \"pelvis\" is not one of", 0) == 0);
  CHECK(
      first_error("[gate]\nwindow_lower = 3.0\nwindow_upper = 1.0\n").rfind("gate.window_upper: must be greater", 0) ==
      0);
  CHECK(first_error("[daemon]\nrt_priority = 1.5\n") == "daemon.rt_priority: expected an integer, got a number");
  CHECK(first_error("[daemon]\nroom_id = \"room 1\"\n").rfind("daemon.room_id:", 0) == 0);
  CHECK(first_error("[source]\nkind = \"usb\"\n").rfind("source.kind:", 0) == 0);
  CHECK(first_error("[gate\n").rfind(": line 1", 0) == 0);
}

TEST_CASE("config: every floating-point key refuses NaN and infinities, naming the key") {
  // Every key whose documented default is a floating-point number, in its section.
  std::istringstream in(default_config_toml());
  std::string line, section;
  int keys = 0;
  while (std::getline(in, line)) {
    if (line.rfind("[", 0) == 0) {
      section = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find(" = ");
    if (line.empty() || line[0] == '#' || eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 3);
    if (value.find('.') == std::string::npos || value.find('"') != std::string::npos || value[0] == '[') continue;
    ++keys;
    for (const char* bad : {"nan", "inf", "-inf"}) {
      const std::string error = first_error("[" + section + "]\n" + key + " = " + bad + "\n");
      INFO(section << "." << key << " = " << bad << " -> " << error);
      CHECK(error.rfind(section + "." + key + ": expected a finite number", 0) == 0);
    }
  }
  CHECK(keys > 20);
}

TEST_CASE("config: a refused file changes nothing, and every error is reported") {
  const ConfigResult r = parse_config("[gate]\nwindow_lower = -2.0\nbogus = 1\n[sim]\nseed = -4\n", "t");
  REQUIRE_FALSE(r.ok());
  CHECK(r.errors.size() == 2);
  // Nothing half-applied: the valid window_lower did not leak into the result.
  CHECK(r.config.pipeline.gate.window_lower == DaemonConfig{}.pipeline.gate.window_lower);
}

TEST_CASE("respgated refuses a bad configuration with exit code 78 and names the key") {
  const std::string path = test::temp_path("bad.toml");
  test::write_file(path, "[gate]\nwindow_upper = \"high\"\n");
  test::ChildProcess p({test::respgated_path(), "--config", path}, {}, test::temp_path("bad.log"));
  REQUIRE(p.started());
  CHECK(p.wait_exit(std::chrono::seconds(10)) == 78);
  const std::string log = p.log();
  INFO(log);
  CHECK(log.find("gate.window_upper: expected a number, got a string") != std::string::npos);
  CHECK(log.find("nothing started") != std::string::npos);
}

TEST_CASE("config: a calibration for another size than the simulated camera is refused, naming file and sizes") {
  const std::string cal = write_calibration("cal-100x80.rgcal", 100, 80);
  CHECK(first_error("[pipeline]\ncalibration_file = \"" + cal + "\"\n[sim]\nwidth = 64\nheight = 48\n") ==
        "pipeline.calibration_file: calibration file \"" + cal +
            "\" does not fit the camera: the distance calibration is for 100x80 pixels, the camera has 64x48");
  CHECK(first_error("[pipeline]\ncalibration_file = \"" + cal + "\"\n[sim]\nwidth = 100\nheight = 80\n") == "accepted");
}

TEST_CASE("respgated refuses a replay whose camera does not fit the calibration with exit code 78, naming both sizes") {
  const std::string cal = write_calibration("cal-100x80-replay.rgcal", 100, 80);
  const std::string session = write_session("session-64x48.rgrec", 64, 48);
  const std::string config = test::temp_path("replay-cal.toml");
  test::write_file(config, "[pipeline]\ncalibration_file = \"" + cal + "\"\n[sim]\nwidth = 100\nheight = 80\n");
  const std::string expected = "pipeline.calibration_file: calibration file \"" + cal +
                               "\" does not fit the camera: the distance calibration is for 100x80 pixels, the "
                               "camera has 64x48";
  check_replay_refused(config, session, expected, "replay-cal");
}

TEST_CASE("a source whose camera cannot go into a session header is refused at start, naming the source and key") {
  const DaemonConfig cfg;
  CameraIntrinsics camera = CameraIntrinsics::with_fov(64, 48, 60.0);
  CHECK(session_header(cfg, CameraOnlySource(camera), "1.0").camera.width == 64);
  camera.fy = std::numeric_limits<double>::quiet_NaN();
  try {
    static_cast<void>(session_header(cfg, CameraOnlySource(camera), "1.0"));
    FAIL("a camera with a NaN focal length was accepted");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "source test camera refused: session header: camera.fy is not finite");
  }
}

TEST_CASE("respgated --check-config accepts the defaults") {
  test::ChildProcess p({test::respgated_path(), "--check-config"}, {}, test::temp_path("check.log"));
  REQUIRE(p.started());
  CHECK(p.wait_exit(std::chrono::seconds(10)) == 0);
}

TEST_CASE("config: windows outside the clinical limits are refused, naming the limit; the limits are configurable") {
  CHECK(first_error("[gate]\nwindow_lower = -1000.0\nwindow_upper = 1000.0\n") ==
        "gate.window_lower: window [-1000, 1000] is below the clinical limit limits.window_min_mm = -5");
  CHECK(first_error("[gate]\nwindow_lower = -1.0\nwindow_upper = 8.0\n") ==
        "gate.window_upper: window [-1, 8] is wider than the clinical limit limits.window_max_width_mm = 6");
  CHECK(first_error("[gate]\nphase_lower = 0.1\nphase_upper = 0.9\n") ==
        "gate.phase_upper: phase window [0.1, 0.9] is wider than the clinical limit limits.phase_max_width = 0.5");
  // Volume windows have their own limits: -1 .. 8 is a narrow window in ml.
  CHECK(first_error("[gate]\nquantity = \"volume_ml\"\nwindow_lower = -1.0\nwindow_upper = 8.0\n") == "accepted");
  CHECK(first_error("[gate]\nquantity = \"volume_ml\"\nwindow_lower = -100.0\nwindow_upper = 400.0\n") ==
        "gate.window_upper: window [-100, 400] is wider than the clinical limit limits.window_max_width_ml = 400");
  // A site that needs wider windows says so in its configuration.
  CHECK(first_error("[gate]\nwindow_lower = -1.0\nwindow_upper = 8.0\n[limits]\nwindow_max_width_mm = 10.0\n") ==
        "accepted");
  CHECK(
      first_error("[limits]\nwindow_max_width_mm = 0.0\n").rfind("limits.window_max_width_mm: value 0 is outside", 0) ==
      0);
  CHECK(first_error("[limits]\nwindow_min_mm = nan\n").rfind("limits.window_min_mm: expected a finite number", 0) == 0);
  const ConfigResult d = parse_config("", "t");
  CHECK(d.config.limits.max_width_mm == 6.0);
  CHECK(d.config.command_rate_per_s == 10.0);
  CHECK(d.config.command_burst == 20);
}

TEST_CASE("config: a USB camera is chosen by VID:PID and serial, and its stream keys are checked together") {
  const ConfigResult r = parse_config(
      "[source]\nkind = \"uvc\"\n[usb]\ncamera_id = \"8086:0B5b\"\nserial = \"048522071234\"\nwidth = 848\n"
      "layout = \"raw_planes\"\nformat_guid = \"2036315a-0000-0010-8000-00aa00389b71\"\n",
      "usb.toml");
  REQUIRE(r.ok());
  CHECK(r.config.source_kind == SourceKind::kUvc);
  CHECK(r.config.usb.vendor_id == 0x8086);
  CHECK(r.config.usb.product_id == 0x0b5b);
  CHECK(r.config.usb.serial == "048522071234");
  CHECK(r.config.usb.width == 848);
  CHECK(r.config.usb.layout == "raw_planes");
  CHECK(first_error("[source]\nkind = \"uvc\"\n").rfind("usb.camera_id: source.kind = \"uvc\" needs", 0) == 0);
  CHECK(first_error("[usb]\ncamera_id = \"80:0b5b\"\n") ==
        "usb.camera_id: \"80:0b5b\" is not a USB id \"vvvv:pppp\" (four hex digits each)");
  CHECK(first_error("[usb]\ncamera_id = \"80860:b5b\"\n").rfind("usb.camera_id: \"80860:b5b\" is not a USB id", 0) ==
        0);
  CHECK(first_error("[source]\nkind = \"uvc\"\n[usb]\ncamera_id = \"8086:0b5b\"\nlayout = \"z16_y16_planes\"\n")
            .rfind("usb.format_guid: usb.layout = \"z16_y16_planes\" needs the camera's format GUID", 0) == 0);
  CHECK(first_error("[usb]\nformat_guid = \"zz\"\n").rfind("usb.format_guid: \"zz\" is not a GUID", 0) == 0);
  CHECK(first_error("[usb]\nserial = \"a\\u0001b\"\n") == "usb.serial: only printable ASCII characters");
}

TEST_CASE("respgated on a USB camera that is not attached stops at start, naming the camera and why") {
  const std::string path = test::temp_path("usb-absent.toml");
  test::write_file(path, "[source]\nkind = \"uvc\"\n[usb]\ncamera_id = \"ffff:fffe\"\n");
  test::ChildProcess p({test::respgated_path(), "--config", path}, {}, test::temp_path("usb-absent.log"));
  REQUIRE(p.started());
  const int code = p.wait_exit(std::chrono::seconds(20));
  const std::string log = p.log();
  INFO(log);
  CHECK(code != 0);
  CHECK(log.find("UVC camera ffff:fffe") != std::string::npos);
  CHECK(log.find("not found") != std::string::npos);
}

TEST_CASE("config: camera.intrinsics_file loads the file; a missing, malformed or wrongly sized one is refused") {
  const CameraIntrinsics file_camera = calibrated_camera(200, 200, 1.1);
  const std::string path = write_intrinsics("intrinsics-200x200.json", file_camera);
  const ConfigResult r = parse_config(intrinsics_config(path), "test.toml");
  REQUIRE(r.ok());
  CHECK(r.config.intrinsics_file == path);
  REQUIRE(r.config.camera_intrinsics);
  CHECK(*r.config.camera_intrinsics == file_camera);
  // The file's model replaces the source's, for the pipeline and the session header.
  const CameraIntrinsics source_camera = CameraIntrinsics::with_fov(200, 200, 60.0);
  CHECK(camera_model(r.config, source_camera) == file_camera);
  CHECK(camera_model(DaemonConfig{}, source_camera) == source_camera);
  const recording::SessionHeader header = session_header(r.config, CameraOnlySource(source_camera), "1.0");
  CHECK(header.camera == file_camera);
  CHECK(header.source.notes == "respgated 1.0, camera intrinsics from " + path);
  CHECK(parse_config(intrinsics_config(""), "test.toml").config == parse_config("", "empty").config);

  const std::string missing = test::temp_path("no-such-intrinsics.json");
  CHECK(first_error(intrinsics_config(missing)) ==
        "camera.intrinsics_file: cannot use intrinsics file \"" + missing + "\": cannot open");
  const std::string bad = test::temp_path("bad-intrinsics.json");
  std::string text = test::read_file(path);
  test::write_file(bad, text.substr(0, text.size() / 2));  // cut short
  CHECK(first_error(intrinsics_config(bad)) ==
        "camera.intrinsics_file: cannot use intrinsics file \"" + bad + "\": not a JSON object");
  text.replace(text.find("\"fx\": "), 6, "\"fx\": -");
  test::write_file(bad, text);
  CHECK(first_error(intrinsics_config(bad))
            .rfind("camera.intrinsics_file: cannot use intrinsics file \"" + bad +
                       "\": fx must be a positive finite number (got -3",
                   0) == 0);
  // The simulator's size is known when the configuration is read: another size is refused now,
  // naming both sizes.
  CHECK(first_error(intrinsics_config(path, "[sim]\nwidth = 64\nheight = 48\n")) ==
        "camera.intrinsics_file: intrinsics file \"" + path +
            "\" does not fit the camera: the intrinsics are for 200x200 pixels, the camera has 64x48");
  const ConfigResult refused = parse_config(intrinsics_config(bad, "[gate]\nwindow_upper = 0.5\n"), "test.toml");
  CHECK(refused.errors.size() == 1);
  CHECK_FALSE(refused.config.camera_intrinsics);  // nothing half-applied
}

TEST_CASE("respgated with camera.intrinsics_file records the file's intrinsics in the session header") {
  const CameraIntrinsics file_camera = calibrated_camera(200, 200, 1.1);
  const std::string path = write_intrinsics("intrinsics-recorded.json", file_camera);
  const std::string config = test::temp_path("intrinsics-recorded.toml");
  test::write_file(config, intrinsics_config(path, "[daemon]\nrealtime = false\n"));
  const std::string dir = test::temp_path("intrinsics-recorded");
  std::filesystem::remove_all(dir);
  const int domain = 100 + static_cast<int>(getpid() % 100);
  test::ChildProcess p(
      {test::respgated_path(), "--config", config, "--record-dir", dir, "--duration", "1.5", "--skip-duplicate-check"},
      {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("intrinsics-recorded.log"));
  REQUIRE(p.started());
  CHECK(p.wait_exit(std::chrono::seconds(30)) == 0);
  const std::string log = p.log();
  INFO(log);
  CHECK(log.find("camera intrinsics from " + path + " instead of the source's") != std::string::npos);
  const auto files = test::files_in(dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents s = test::read_session(files[0]);
  REQUIRE(s.opened);
  CHECK(s.header.camera == file_camera);  // every field, bit for bit (the JSON round trip is exact)
  CHECK(s.header.camera.fx != SimPhantom(PhantomConfig{}).intrinsics().fx);
  CHECK(s.header.source.notes.find("camera intrinsics from " + path) != std::string::npos);
  CHECK(s.signals.size() > 10);
}

TEST_CASE("respgatectl replay with camera.intrinsics_file runs the pipeline on the file's camera model") {
  const std::string session = test::temp_path("intrinsics-replay.rgrec");
  REQUIRE(test::make_sim_session(session, 20.0, 160, 160));
  const test::SessionContents contents = test::read_session(session);
  REQUIRE(contents.opened);
  const auto replay_csv = [&](const std::string& name, const std::string& config_text) {
    const std::string csv = test::temp_path(name + ".csv");
    std::string command = test::respgatectl_path() + " replay " + session + " --csv " + csv;
    if (!config_text.empty()) {
      const std::string config = test::temp_path(name + ".toml");
      // The configuration's simulator is checked against the file too (as for a calibration).
      test::write_file(config, config_text + "[sim]\nwidth = 160\nheight = 160\n");
      command += " --config " + config;
    }
    REQUIRE(test::run(command + " 2>/dev/null") == 0);
    return test::read_file(csv);
  };
  const std::string own = replay_csv("intrinsics-none", "");
  // The header's own camera through the file: the same decisions, byte for byte.
  const std::string same = replay_csv(
      "intrinsics-same", intrinsics_config(write_intrinsics("intrinsics-same.json", contents.header.camera)));
  CHECK(same == own);
  // A camera model 10 % longer in focal length: other rays, other signals.
  const std::string longer =
      replay_csv("intrinsics-longer",
                 intrinsics_config(write_intrinsics("intrinsics-longer.json", calibrated_camera(160, 160, 1.1))));
  CHECK(longer != own);
  CHECK(test::read_csv(test::temp_path("intrinsics-longer.csv")).rows.size() ==
        test::read_csv(test::temp_path("intrinsics-none.csv")).rows.size());
}

TEST_CASE(
    "respgated refuses at start an intrinsics file of another size than the source's frames, or a malformed one") {
  const std::string session = write_session("session-64x48-intrinsics.rgrec", 64, 48);
  const std::string path = write_intrinsics("intrinsics-100x80.json", calibrated_camera(100, 80, 1.0));
  const std::string config = test::temp_path("replay-intrinsics.toml");
  // The simulator's size fits (the replay's camera is known only when the file is opened).
  test::write_file(config, intrinsics_config(path, "[sim]\nwidth = 100\nheight = 80\n"));
  const std::string expected = "camera.intrinsics_file: intrinsics file \"" + path +
                               "\" does not fit the camera: the intrinsics are for 100x80 pixels, the camera has 64x48";
  check_replay_refused(config, session, expected, "replay-intrinsics");
  SECTION("respgated, a malformed file") {
    const std::string bad = test::temp_path("intrinsics-malformed.json");
    test::write_file(bad, "{\"format\": \"respgate-camera-intrinsics\", \"version\": 1, \"width\": 100}");
    test::write_file(config, intrinsics_config(bad));
    test::ChildProcess p({test::respgated_path(), "--config", config, "--skip-duplicate-check"}, {},
                         test::temp_path("malformed-intrinsics.log"));
    REQUIRE(p.started());
    CHECK(p.wait_exit(std::chrono::seconds(20)) == 78);
    const std::string log = p.log();
    INFO(log);
    CHECK(log.find("camera.intrinsics_file: cannot use intrinsics file \"" + bad + "\": height is missing") !=
          std::string::npos);
    CHECK(log.find("nothing started") != std::string::npos);
  }
}

TEST_CASE("config: breath-hold gating keys, their band within the clinical limits, the phantom's breath-hold session") {
  const ConfigResult d = parse_config("[gate]\nmode = \"breath_hold\"\n", "t");
  REQUIRE(d.ok());
  const BreathHoldParams& b = d.config.pipeline.gate.breath_hold;
  CHECK(d.config.pipeline.gate.mode == GateMode::kBreathHold);
  CHECK(b.lower == 8.0);
  CHECK(b.upper == 12.0);
  CHECK(b.settling_s == 2.0);
  CHECK(b.stability_tolerance == 1.0);
  CHECK(b.max_hold_s == 25.0);
  CHECK(b.reference_half_width == 2.0);
  CHECK(first_error("[gate]\nmode = \"breath_hold\"\nbreath_hold_lower = 1.0\nbreath_hold_upper = 5.0\n") ==
        "gate.breath_hold_lower: breath-hold band [1, 5] is below the clinical limit limits.breath_hold_min_mm = 3");
  CHECK(first_error("[gate]\nmode = \"breath_hold\"\nbreath_hold_lower = 10.0\nbreath_hold_upper = 9.0\n") ==
        "gate.breath_hold_upper: must be greater than gate.breath_hold_lower (10), got 9");
  CHECK(first_error("[gate]\nbreath_hold_max_hold_s = 120.0\n")
            .rfind("gate.breath_hold_max_hold_s: value 120 is outside", 0) == 0);
  // In volume, the band has the volume limits.
  CHECK(first_error("[gate]\nmode = \"breath_hold\"\nquantity = \"volume_ml\"\n") ==
        "gate.breath_hold_lower: breath-hold band [8, 12] is below the clinical limit limits.breath_hold_min_ml = 180");
  CHECK(first_error("[gate]\nmode = \"breath_hold\"\nquantity = \"volume_ml\"\nbreath_hold_lower = 500.0\n"
                    "breath_hold_upper = 700.0\n") == "accepted");
  // The phantom plays the breath-hold session when asked to.
  CHECK_FALSE(d.config.sim.waveform);
  const ConfigResult s = parse_config("[sim]\nbreathing = \"breath_hold\"\nbreath_hold_start_s = 12.0\n", "t");
  REQUIRE(s.ok());
  REQUIRE(s.config.sim.waveform);
  CHECK(s.config.sim.waveform->duration_s() > 150.0);
}
