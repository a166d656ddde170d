#pragma once
// respgated's configuration: a TOML file whose every key has a documented default.
// An unknown key, a wrong type or a value out of range is refused with a message that names
// the key; the daemon then does not start (exit code 78, EX_CONFIG: systemd does not restart).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/gating/window_limits.hpp"
#include "core/pipeline/pipeline.hpp"
#include "drivers/sim/sim_phantom.hpp"

namespace respgate {

// Where frames come from (source.kind). A type, not a string: every place that treats the
// kinds differently is found by the compiler when a kind (a real camera) is added.
enum class SourceKind { kSim, kReplay, kUvc };
// "sim", "replay", "uvc": the configuration's and the session file's words
const char* source_kind_name(SourceKind kind);
// Simulated or recorded frames, never a patient: --arm-at-start and --skip-duplicate-check are
// allowed only for these.
constexpr bool is_test_source(SourceKind kind) { return kind == SourceKind::kSim || kind == SourceKind::kReplay; }

// source.kind = "uvc": a USB Video Class depth camera (usb.*; drivers/usb/uvc_frame_source.hpp).
struct UsbCameraConfig {
  std::uint16_t vendor_id = 0, product_id = 0;  // usb.camera_id "vvvv:pppp"; 0:0 = not set
  std::string serial;                           // "" : the first camera with the VID:PID
  int width = 640, height = 480;
  double frame_rate_hz = 20.0;
  std::string layout = "z16";  // z16, z16_y16_planes, z16_y16_interleaved, raw_planes
  std::string format_guid;     // the vendor's format GUID, for every layout but z16
  double depth_unit_mm = 1.0;  // one Z16 LSB (or of the raw decode's output)
  double hfov_deg = 70.0;      // the nominal camera model until an optical calibration is loaded
  int amplitude_without_y16 = 3000;
  double modulation_hz = 20e6;  // raw_planes: the camera's modulation frequency

  bool operator==(const UsbCameraConfig&) const = default;
};

// Where and what respgated records (daemon/respgated/recorder_loop.hpp).
struct RecordingConfig {
  std::string directory;           // "" : $STATE_DIRECTORY/sessions under systemd, otherwise no recording
  bool frames = false;             // also the depth frames (about 160 kB each at 200x200), not only signals
  bool audit_required = false;     // hold the beam (recording_failed) when decisions cannot be recorded
  int audit_max_lag_ms = 1000;     // a decision not written within this long counts as not recorded
  double max_file_minutes = 60.0;  // a new session file once the current one is this old (0: never)
  double max_total_gb = 0.0;       // the oldest session files are deleted beyond this (0: unlimited)

  bool operator==(const RecordingConfig&) const = default;
};

struct DaemonConfig {
  std::string room_id = "room1";
  int dds_domain_id = -1;  // -1: not configured (RESPGATE_DDS_DOMAIN, else Cyclone's default)
  std::string log_level = "info";
  bool realtime = true;  // try SCHED_FIFO + mlockall; run without when refused
  int rt_priority = 70;  // of the acquisition and processing threads (1..80)
  double frame_timeout_periods = 1.5;
  int status_period_ms = 1000;
  double couch_check_period_s = 5.0;     // the couch re-check, off the real-time path
  int source_lost_after_ms = 500;        // no frame for this long: the source is lost and reopened
  double source_lost_restart_s = 300.0;  // lost this long: the systemd watchdog is not fed (0: never)
  int duplicate_check_ms = 2000;         // at start: how long to look for another daemon of the room
  int couch_check_misses = 3;            // re-checks in a row that find no couch hold (couch_moved)
  bool replay_couch_check = false;       // run the live re-check on a replay too (QA; timing-dependent)
  SourceKind source_kind = SourceKind::kSim;
  PhantomConfig sim;
  // sim.breathing: "cycles" (the phantom's own) or "breath_hold" (a DIBH session,
  // drivers/sim/breath_hold_session.hpp, set into sim.waveform once the keys are read).
  std::string sim_breathing = "cycles";
  double sim_breath_hold_start_s = 40.0;  // sim.breath_hold_start_s: free breathing before the first hold
  UsbCameraConfig usb;                    // source.kind = "uvc"
  PipelineConfig pipeline;
  std::string calibration_file;  // pipeline.calibration_file; loaded into pipeline.calibration
  // camera.intrinsics_file (respgate-calibrate optical), loaded into camera_intrinsics; unset:
  // the source's own intrinsics.
  std::string intrinsics_file;
  std::optional<CameraIntrinsics> camera_intrinsics;
  std::string gate_region = "abdomen";
  bool arm_at_start = false;  // only with the simulated or replayed source (demos, tests)
  RecordingConfig recording;  // recording.*
  // Clinical limits on the gate's windows (limits.*), for the configuration and every command.
  WindowLimits limits;
  // Operator commands: per-issuer rate limit (commands.*).
  double command_rate_per_s = 10.0;
  int command_burst = 20;
  // source.kind = "replay": a recorded session instead of a camera.
  std::string replay_file;
  bool replay_realtime_pacing = true;
  int replay_loops = 1;  // 0: for ever
  // security.development_setup: --require-security lets an unsecured participant run (with a
  // warning). For development benches only.
  bool security_development_setup = false;

  bool operator==(const DaemonConfig&) const = default;
};

struct ConfigError {
  std::string key;      // dotted key, e.g. "gate.window_lower" ("" for a syntax error)
  std::string message;  // what is wrong, readable on its own
};

struct ConfigResult {
  DaemonConfig config;
  std::vector<ConfigError> errors;
  [[nodiscard]] bool ok() const { return errors.empty(); }
  [[nodiscard]] std::string describe_errors(const std::string& origin) const;
};

// The distance calibration (pipeline.calibration_file) against the camera's image size, with
// core's calibration_fits_camera(): nullopt when it fits or there is none, else the error for
// pipeline.calibration_file naming the file and both sizes. The configuration checks the
// simulator's size; every source's camera is checked again when it is opened (a replay's size
// is its file's), before a Pipeline is built on it.
std::optional<ConfigError> check_calibration_for_camera(const DaemonConfig& cfg, const CameraIntrinsics& camera);

// The intrinsics file (camera.intrinsics_file) against the size of the source's frames: nullopt
// when it fits or there is none, else the error for camera.intrinsics_file naming the file and
// both sizes. Checked as the calibration is: the simulator's size by the configuration, every
// source's when it is opened.
std::optional<ConfigError> check_intrinsics_for_camera(const DaemonConfig& cfg, const CameraIntrinsics& camera);
// Both checks of the configuration against the opened source's camera, every error found.
std::vector<ConfigError> check_config_for_camera(const DaemonConfig& cfg, const CameraIntrinsics& camera);
// The camera model the pipeline (rays, undistortion, couch re-check) works with and the session
// header records: camera.intrinsics_file's when configured, else the source's own.
CameraIntrinsics camera_model(const DaemonConfig& cfg, const CameraIntrinsics& source_camera);

// From TOML text; origin names the source in messages (a path, or "<built-in>").
ConfigResult parse_config(const std::string& toml_text, const std::string& origin);
ConfigResult load_config_file(const std::string& path);

// The defaults live in two places, the struct initialisers (what an empty file gives) and the
// key table (what --print-config documents): the keys where setting the table's default
// changes the configuration, i.e. where the two disagree. Empty when they agree (a test).
std::vector<std::string> keys_whose_default_differs();
std::size_t config_key_count();
// Every dotted key of the key table, in its order (the custom regions' array is not one).
std::vector<std::string> config_keys();

// Every key with its default and documentation, as a TOML file (respgated --print-config).
std::string default_config_toml();

// Region names the gate may use, in the session's region order.
const std::vector<std::string>& region_names_by_index();

}  // namespace respgate
