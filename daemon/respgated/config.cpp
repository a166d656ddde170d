#include "daemon/respgated/config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <toml++/toml.h>

#include "drivers/calibration/calibration_file.hpp"
#include "drivers/calibration/intrinsics_file.hpp"
#include "drivers/sim/breath_hold_session.hpp"
#include "drivers/usb/uvc_descriptors.hpp"

namespace respgate {

namespace {

// One configuration key: its documentation, and how to read it into DaemonConfig.
struct KeySpec {
  std::string key;
  std::string default_toml;  // the default as it appears in TOML
  std::string doc;
  // Returns an empty string when accepted, otherwise the reason (the key is added by the caller).
  std::function<std::string(const toml::node&, DaemonConfig&)> apply;
};

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date or time";
  }
}

std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

KeySpec real(const std::string& key, const std::string& default_toml, const std::string& doc, double lo, double hi,
             std::function<void(DaemonConfig&, double)> set) {
  return {key, default_toml, doc + " [" + show(lo) + " .. " + show(hi) + "]",
          [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_number()) return "expected a number, got " + type_name(n);
            const double v = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
            if (!std::isfinite(v)) return "expected a finite number, got " + show(v);
            if (v < lo || v > hi) return "value " + show(v) + " is outside [" + show(lo) + ", " + show(hi) + "]";
            set(c, v);
            return {};
          }};
}

KeySpec integer(const std::string& key, const std::string& default_toml, const std::string& doc, std::int64_t lo,
                std::int64_t hi, std::function<void(DaemonConfig&, std::int64_t)> set) {
  return {key, default_toml, doc + " [" + std::to_string(lo) + " .. " + std::to_string(hi) + "]",
          [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_integer()) return "expected an integer, got " + type_name(n);
            const std::int64_t v = n.as_integer()->get();
            if (v < lo || v > hi)
              return "value " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "]";
            set(c, v);
            return {};
          }};
}

KeySpec boolean(const std::string& key, const std::string& default_toml, const std::string& doc,
                std::function<void(DaemonConfig&, bool)> set) {
  return {key, default_toml, doc, [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_boolean()) return "expected true or false, got " + type_name(n);
            set(c, n.as_boolean()->get());
            return {};
          }};
}

KeySpec choice(const std::string& key, const std::string& default_value, const std::string& doc,
               const std::vector<std::string>& allowed, std::function<void(DaemonConfig&, const std::string&)> set) {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
  return {key, "\"" + default_value + "\"", doc + " (one of " + list + ")",
          [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_string()) return "expected a string, got " + type_name(n);
            const std::string v = n.as_string()->get();
            for (const auto& a : allowed)
              if (a == v) {
                set(c, v);
                return {};
              }
            return "\"" + v + "\" is not one of " + list;
          }};
}

KeySpec text(const std::string& key, const std::string& default_value, const std::string& doc, std::size_t max_len,
             std::function<void(DaemonConfig&, const std::string&)> set) {
  return {key, "\"" + default_value + "\"", doc, [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_string()) return "expected a string, got " + type_name(n);
            const std::string v = n.as_string()->get();
            if (v.empty() || v.size() > max_len) return "must be 1 to " + std::to_string(max_len) + " characters";
            for (const char ch : v)
              if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
                return "\"" + v + "\" may contain only letters, digits, '-', '_' and '.'";
            set(c, v);
            return {};
          }};
}

// Why v cannot be a path; "" when it can.
std::string path_problem(const std::string& v) {
  if (v.size() > 4000) return "a path of at most 4000 characters";
  for (const char ch : v)
    if (static_cast<unsigned char>(ch) < 0x20) return "the path contains a control character";
  return {};
}

// A file or directory path: any non-empty text without control characters, or "" (unset).
KeySpec path_key(const std::string& key, const std::string& doc,
                 std::function<void(DaemonConfig&, const std::string&)> set) {
  return {key, "\"\"", doc, [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_string()) return "expected a string, got " + type_name(n);
            const std::string v = n.as_string()->get();
            if (std::string why = path_problem(v); !why.empty()) return why;
            set(c, v);
            return {};
          }};
}

// usb.camera_id: "vvvv:pppp" in hex, as lsusb and respgatectl devices print it, or "" (unset).
std::optional<std::pair<std::uint16_t, std::uint16_t>> parse_usb_id(const std::string& v) {
  if (v.size() != 9 || v[4] != ':') return std::nullopt;
  const auto hex4 = [&](std::size_t at) -> std::optional<std::uint16_t> {
    std::uint32_t value = 0;
    for (std::size_t i = at; i < at + 4; ++i) {
      if (!std::isxdigit(static_cast<unsigned char>(v[i]))) return std::nullopt;
      value = 16 * value + static_cast<std::uint32_t>(std::stoi(std::string(1, v[i]), nullptr, 16));
    }
    return static_cast<std::uint16_t>(value);
  };
  const auto vendor = hex4(0), product = hex4(5);
  if (!vendor || !product) return std::nullopt;
  return std::make_pair(*vendor, *product);
}

KeySpec usb_camera_id_key() {
  return {"usb.camera_id", "\"\"",
          "The camera's USB vendor and product id, \"vvvv:pppp\" in hex (lsusb, respgatectl devices); required with "
          "source.kind = \"uvc\"",
          [](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_string()) return "expected a string, got " + type_name(n);
            const std::string v = n.as_string()->get();
            if (v.empty()) {
              c.usb.vendor_id = c.usb.product_id = 0;
              return {};
            }
            const auto id = parse_usb_id(v);
            if (!id) return "\"" + v.substr(0, 40) + "\" is not a USB id \"vvvv:pppp\" (four hex digits each)";
            c.usb.vendor_id = id->first;
            c.usb.product_id = id->second;
            return {};
          }};
}

// Text that may be empty (unset): printable ASCII, at most max_len characters, and whatever
// valid() adds ("" when fine, else why not).
KeySpec optional_text(const std::string& key, const std::string& doc, std::size_t max_len,
                      std::function<std::string(const std::string&)> valid,
                      std::function<void(DaemonConfig&, const std::string&)> set) {
  return {key, "\"\"", doc, [=](const toml::node& n, DaemonConfig& c) -> std::string {
            if (!n.is_string()) return "expected a string, got " + type_name(n);
            const std::string v = n.as_string()->get();
            if (v.size() > max_len) return "at most " + std::to_string(max_len) + " characters";
            for (const char ch : v)
              if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) > 0x7e)
                return "only printable ASCII characters";
            if (!v.empty())
              if (std::string why = valid(v); !why.empty()) return why;
            set(c, v);
            return {};
          }};
}

HeadDirection parse_head(const std::string& s) {
  if (s == "auto") return HeadDirection::kAuto;
  if (s == "image_bottom") return HeadDirection::kImageBottom;
  if (s == "image_left") return HeadDirection::kImageLeft;
  if (s == "image_right") return HeadDirection::kImageRight;
  return HeadDirection::kImageTop;
}

// The DIBH session played so that the abdomen's displacement follows its levels in mm.
std::shared_ptr<const BreathingWaveform> breath_hold_phantom(const DaemonConfig& c) {
  BreathHoldSession session;
  session.free_breathing_s = c.sim_breath_hold_start_s;
  session.rate_bpm = c.sim.rate_bpm;
  return std::make_shared<const BreathingWaveform>(breath_hold_phantom_waveform(session, c.sim.abdomen_amplitude_mm));
}

GateMode gate_mode_from_name(const std::string& v) {
  if (v == "phase") return GateMode::kPhase;
  return v == "breath_hold" ? GateMode::kBreathHold : GateMode::kAmplitude;
}

// Breath-hold gating (core/gating/breath_hold.hpp). The band's default, +8 .. +12 mm, is chosen
// (a deep inspiration of about 1 cm on the surface, +-2 mm); 25 s is the upper end of the
// 20-25 s that DIBH holds typically last; settling, tolerance and half-width are chosen.
void add_breath_hold_keys(std::vector<KeySpec>& s) {
  s.push_back(real("gate.breath_hold_lower", "8.0",
                   "Breath-hold band, lower edge, relative to the free-breathing end-exhale baseline (mm or ml)",
                   -1000.0, 10000.0, [](DaemonConfig& c, double v) { c.pipeline.gate.breath_hold.lower = v; }));
  s.push_back(real("gate.breath_hold_upper", "12.0", "Breath-hold band, upper edge (mm or ml)", -1000.0, 10000.0,
                   [](DaemonConfig& c, double v) { c.pipeline.gate.breath_hold.upper = v; }));
  s.push_back(real("gate.breath_hold_settling_s", "2.0",
                   "The level must stay in the band and within the stability tolerance this long before the beam", 0.5,
                   10.0, [](DaemonConfig& c, double v) { c.pipeline.gate.breath_hold.settling_s = v; }));
  s.push_back(
      real("gate.breath_hold_stability_tolerance", "1.0",
           "Largest spread (max - min) of the level while it settles (mm or ml); more starts the settling again", 0.05,
           1000.0, [](DaemonConfig& c, double v) { c.pipeline.gate.breath_hold.stability_tolerance = v; }));
  s.push_back(real("gate.breath_hold_max_hold_s", "25.0",
                   "Longest hold, from entering the band; beyond it holds (hold_time_exceeded) until the level left "
                   "the band",
                   5.0, 60.0, [](DaemonConfig& c, double v) { c.pipeline.gate.breath_hold.max_hold_s = v; }));
  s.push_back(real("gate.breath_hold_reference_half_width", "2.0",
                   "set_breath_hold_reference: the band becomes the reference hold's mean level +- this (mm or ml)",
                   0.1, 500.0,
                   [](DaemonConfig& c, double v) { c.pipeline.gate.breath_hold.reference_half_width = v; }));
}

const std::vector<KeySpec>& key_specs() {
  static const std::vector<KeySpec> specs = [] {
    std::vector<KeySpec> s;
    // [daemon]
    s.push_back(text("daemon.room_id", "room1", "Treatment room this daemon serves; the DDS key of every topic", 63,
                     [](DaemonConfig& c, const std::string& v) { c.room_id = v; }));
    s.push_back(choice("daemon.log_level", "info", "Log level", {"trace", "debug", "info", "warn", "error"},
                       [](DaemonConfig& c, const std::string& v) { c.log_level = v; }));
    s.push_back(boolean(
        "daemon.realtime", "true",
        "Run acquisition and processing under SCHED_FIFO with memory locked; when refused, run without and report it",
        [](DaemonConfig& c, bool v) { c.realtime = v; }));
    s.push_back(integer("daemon.rt_priority", "70", "SCHED_FIFO priority of the real-time threads", 1, 80,
                        [](DaemonConfig& c, std::int64_t v) { c.rt_priority = static_cast<int>(v); }));
    s.push_back(real("daemon.frame_timeout_periods", "1.5",
                     "A frame later than this many frame periods holds the beam (no_fresh_frame)", 1.1, 5.0,
                     [](DaemonConfig& c, double v) { c.frame_timeout_periods = v; }));
    s.push_back(integer("daemon.status_period_ms", "1000", "Period of DaemonStatus samples", 100, 10000,
                        [](DaemonConfig& c, std::int64_t v) { c.status_period_ms = static_cast<int>(v); }));
    s.push_back(
        real("daemon.couch_check_period_s", "5.0",
             "The couch is detected again this often, off the real-time path; moved or tilted holds (couch_moved)", 0.5,
             600.0, [](DaemonConfig& c, double v) { c.couch_check_period_s = v; }));
    s.push_back(
        integer("daemon.source_lost_after_ms", "500",
                "No frame for this long (at least 3 frame periods): the camera is lost, holds (camera_fault) and "
                "is reopened, after 0.1, 0.2, 0.4 ... s, at most every 2 s",
                100, 60'000, [](DaemonConfig& c, std::int64_t v) { c.source_lost_after_ms = static_cast<int>(v); }));
    s.push_back(
        {"daemon.source_lost_restart_s", "300.0",
         "The camera lost this long: the systemd watchdog is no longer fed, so that systemd restarts the daemon "
         "(last resort; reopening goes on meanwhile); 0: never [0, or 10 .. 86400]",
         [](const toml::node& n, DaemonConfig& c) -> std::string {
           if (!n.is_number()) return "expected a number, got " + type_name(n);
           const double v = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
           if (!std::isfinite(v)) return "expected a finite number, got " + show(v);
           if (v != 0.0 && (v < 10.0 || v > 86400.0))
             return "value " + show(v) + " is neither 0 nor inside [10, 86400]";
           c.source_lost_restart_s = v;
           return {};
         }});
    s.push_back(
        integer("daemon.duplicate_check_ms", "2000",
                "At start, look this long over DDS for another respgated serving the room (it must cover discovery "
                "and the DDS Security handshake); one found: exit code 69, nothing started",
                200, 30'000, [](DaemonConfig& c, std::int64_t v) { c.duplicate_check_ms = static_cast<int>(v); }));
    s.push_back(
        integer("daemon.couch_check_misses", "3",
                "Re-checks in a row that find no couch hold (couch_moved); one miss is no evidence that the couch "
                "moved, a couch found elsewhere holds at once",
                1, 20, [](DaemonConfig& c, std::int64_t v) { c.couch_check_misses = static_cast<int>(v); }));
    s.push_back(boolean("daemon.replay_couch_check", "false",
                        "Run the live couch re-check on a replay too (QA of the re-check; its verdicts then depend on "
                        "thread timing, so decisions may differ from the offline replay's)",
                        [](DaemonConfig& c, bool v) { c.replay_couch_check = v; }));
    // [dds]
    s.push_back(integer("dds.domain_id", "-1",
                        "DDS domain to join; -1: RESPGATE_DDS_DOMAIN, else Cyclone's default (--domain overrides it)",
                        -1, 230, [](DaemonConfig& c, std::int64_t v) { c.dds_domain_id = static_cast<int>(v); }));
    // [source]
    s.push_back(
        choice("source.kind", "sim",
               "Frame source: the simulated breathing phantom, a recorded session (source.replay_file), or "
               "a USB Video Class depth camera (usb.*)",
               {"sim", "replay", "uvc"}, [](DaemonConfig& c, const std::string& v) {
                 c.source_kind = v == "replay" ? SourceKind::kReplay : v == "uvc" ? SourceKind::kUvc : SourceKind::kSim;
               }));
    // [source] replay: a recorded session instead of a camera.
    s.push_back(path_key("source.replay_file", "The session file (.rgrec) source.kind = \"replay\" plays",
                         [](DaemonConfig& c, const std::string& v) { c.replay_file = v; }));
    s.push_back(choice("source.replay_pacing", "realtime",
                       "Replay at the recorded frame times, or as fast as processing goes (QA, soak tests)",
                       {"realtime", "fast"},
                       [](DaemonConfig& c, const std::string& v) { c.replay_realtime_pacing = v == "realtime"; }));
    s.push_back(integer("source.replay_loops", "1",
                        "How many times the file is played, each pass continuing the last one's time (0: for ever)", 0,
                        1'000'000, [](DaemonConfig& c, std::int64_t v) { c.replay_loops = static_cast<int>(v); }));
    // [usb] source.kind = "uvc": the camera and its stream.
    s.push_back(usb_camera_id_key());
    s.push_back(optional_text(
        "usb.serial", "The camera's serial number (respgatectl devices); empty: the first camera with usb.camera_id",
        126, [](const std::string&) { return std::string(); },
        [](DaemonConfig& c, const std::string& v) { c.usb.serial = v; }));
    s.push_back(integer("usb.width", "640", "Depth image width, pixels (a size the camera offers)", 16, 4096,
                        [](DaemonConfig& c, std::int64_t v) { c.usb.width = static_cast<int>(v); }));
    s.push_back(integer("usb.height", "480", "Depth image height, pixels", 16, 4096,
                        [](DaemonConfig& c, std::int64_t v) { c.usb.height = static_cast<int>(v); }));
    s.push_back(real("usb.frame_rate_hz", "20.0", "Frame rate asked of the camera (the nearest it offers is taken)",
                     1.0, 400.0, [](DaemonConfig& c, double v) { c.usb.frame_rate_hz = v; }));
    s.push_back(choice("usb.layout", "z16",
                       "What a frame holds: depth alone, depth then amplitude, depth and amplitude interleaved, or "
                       "the four raw correlation samples (decoded here)",
                       {"z16", "z16_y16_planes", "z16_y16_interleaved", "raw_planes"},
                       [](DaemonConfig& c, const std::string& v) { c.usb.layout = v; }));
    s.push_back(optional_text(
        "usb.format_guid", "The camera's format GUID as lsusb -v prints it; required for every layout but z16", 36,
        [](const std::string& v) {
          return uvc::parse_uvc_guid(v) ? std::string()
                                        : "\"" + v + "\" is not a GUID xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx";
        },
        [](DaemonConfig& c, const std::string& v) { c.usb.format_guid = v; }));
    s.push_back(real("usb.depth_unit_mm", "1.0", "Value of one depth LSB, mm", 0.001, 100.0,
                     [](DaemonConfig& c, double v) { c.usb.depth_unit_mm = v; }));
    s.push_back(real("usb.hfov_deg", "70.0",
                     "Horizontal field of view of the nominal camera model (used until an optical calibration is "
                     "given)",
                     10.0, 170.0, [](DaemonConfig& c, double v) { c.usb.hfov_deg = v; }));
    s.push_back(integer("usb.amplitude_without_y16", "3000",
                        "Amplitude given to every pixel of a camera that sends depth alone (above the mask's minimum)",
                        1, 65534,
                        [](DaemonConfig& c, std::int64_t v) { c.usb.amplitude_without_y16 = static_cast<int>(v); }));
    s.push_back(real("usb.modulation_hz", "20000000.0", "raw_planes: the camera's modulation frequency, Hz", 1e5, 1e9,
                     [](DaemonConfig& c, double v) { c.usb.modulation_hz = v; }));
    // [camera] The camera model from an optical calibration, loaded and validated here.
    s.push_back(
        {"camera.intrinsics_file", "\"\"",
         "Camera intrinsics file written by respgate-calibrate optical (fx, fy, cx, cy, k1, k2, k3, p1, p2): used "
         "instead of the source's own intrinsics by the pipeline (rays, undistortion) and stored in the session "
         "header (empty: the source's own); a file that cannot be loaded, or is for another image size than the "
         "source's frames, refuses the configuration",
         [](const toml::node& n, DaemonConfig& c) -> std::string {
           if (!n.is_string()) return "expected a string, got " + type_name(n);
           const std::string path = n.as_string()->get();
           if (std::string why = path_problem(path); !why.empty()) return why;
           c.intrinsics_file = path;
           c.camera_intrinsics.reset();
           if (path.empty()) return {};
           std::string why;
           const std::optional<IntrinsicsCalibration> loaded = load_intrinsics_calibration(path, why);
           if (!loaded) return "cannot use intrinsics file \"" + path + "\": " + why;
           c.camera_intrinsics = loaded->camera;
           return {};
         }});
    // [recording]
    s.push_back(
        path_key("recording.directory",
                 "Directory of the session files (one per run); empty: $STATE_DIRECTORY/sessions under systemd, "
                 "otherwise nothing is recorded",
                 [](DaemonConfig& c, const std::string& v) { c.recording.directory = v; }));
    s.push_back(boolean("recording.frames", "false",
                        "Record the depth frames too (about 160 kB each at 200x200), not only signals and decisions",
                        [](DaemonConfig& c, bool v) { c.recording.frames = v; }));
    s.push_back(boolean("recording.audit_required", "false",
                        "Hold the beam (recording_failed) whenever decisions cannot be recorded",
                        [](DaemonConfig& c, bool v) { c.recording.audit_required = v; }));
    s.push_back(integer("recording.audit_max_lag_ms", "1000",
                        "A decision not written to the file within this long counts as not recorded", 100, 60'000,
                        [](DaemonConfig& c, std::int64_t v) { c.recording.audit_max_lag_ms = static_cast<int>(v); }));
    s.push_back(
        {"recording.max_file_minutes", "60.0",
         "A new session file (a full header, the next file_index) once the current one is this old, at a record "
         "boundary: nothing is lost or written twice; 0: one file per run [0, or 0.01 .. 10080]",
         [](const toml::node& n, DaemonConfig& c) -> std::string {
           if (!n.is_number()) return "expected a number, got " + type_name(n);
           const double v = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
           if (!std::isfinite(v)) return "expected a finite number, got " + show(v);
           if (v != 0.0 && (v < 0.01 || v > 10080.0))
             return "value " + show(v) + " is neither 0 (never) nor inside [0.01, 10080] minutes";
           c.recording.max_file_minutes = v;
           return {};
         }});
    s.push_back(real("recording.max_total_gb", "0.0",
                     "When the session files in recording.directory take more than this, the oldest are deleted "
                     "first (never the current file; a warning is logged); 0: unlimited",
                     0.0, 1e6, [](DaemonConfig& c, double v) { c.recording.max_total_gb = v; }));
    // [sim]
    s.push_back(integer("sim.width", "200", "Simulated camera width, pixels", 32, 1024,
                        [](DaemonConfig& c, std::int64_t v) { c.sim.width = static_cast<int>(v); }));
    s.push_back(integer("sim.height", "200", "Simulated camera height, pixels", 32, 1024,
                        [](DaemonConfig& c, std::int64_t v) { c.sim.height = static_cast<int>(v); }));
    s.push_back(real("sim.frame_rate_hz", "20.0", "Simulated frame rate", 1.0, 100.0,
                     [](DaemonConfig& c, double v) { c.sim.frame_rate_hz = v; }));
    s.push_back(real("sim.camera_height_mm", "1300.0", "Camera above the couch top", 700.0, 2500.0,
                     [](DaemonConfig& c, double v) { c.sim.camera_height_mm = v; }));
    s.push_back(real("sim.camera_tilt_deg", "2.0", "Camera mount tilt towards the head", -20.0, 20.0,
                     [](DaemonConfig& c, double v) { c.sim.camera_tilt_deg = v; }));
    s.push_back(real("sim.rate_bpm", "15.0", "Breathing rate, breaths per minute", 3.0, 30.0,
                     [](DaemonConfig& c, double v) { c.sim.rate_bpm = v; }));
    s.push_back(real("sim.thorax_amplitude_mm", "4.0", "Peak-to-peak rise of the thorax", 0.0, 40.0,
                     [](DaemonConfig& c, double v) { c.sim.thorax_amplitude_mm = v; }));
    s.push_back(real("sim.abdomen_amplitude_mm", "8.0", "Peak-to-peak rise of the abdomen", 0.0, 40.0,
                     [](DaemonConfig& c, double v) { c.sim.abdomen_amplitude_mm = v; }));
    s.push_back(
        choice("sim.breathing", "cycles",
               "The phantom's breathing: its own cycles, or \"breath_hold\": a DIBH session (free breathing, "
               "three 20 s holds at +10 mm, one drifting out of the band, one of 35 s) on the abdomen's displacement",
               {"cycles", "breath_hold"}, [](DaemonConfig& c, const std::string& v) { c.sim_breathing = v; }));
    s.push_back(real("sim.breath_hold_start_s", "40.0",
                     "sim.breathing = \"breath_hold\": free breathing (at sim.rate_bpm) before the first hold", 0.0,
                     600.0, [](DaemonConfig& c, double v) { c.sim_breath_hold_start_s = v; }));
    s.push_back(real("sim.cycle_variation", "0.05", "Relative cycle-to-cycle variation of period and amplitude", 0.0,
                     0.3, [](DaemonConfig& c, double v) { c.sim.cycle_variation = v; }));
    s.push_back(real("sim.noise_mm", "6.0", "Depth noise sigma on the couch under the camera (falls with amplitude)",
                     0.0, 50.0, [](DaemonConfig& c, double v) { c.sim.noise_mm_at_ref = v; }));
    s.push_back(integer("sim.seed", "1", "Random seed: same seed, same frames", 0, 1'000'000'000,
                        [](DaemonConfig& c, std::int64_t v) { c.sim.seed = static_cast<std::uint64_t>(v); }));
    s.push_back(real("sim.stop_after_s", "-1.0",
                     "Fault test: stop delivering frames after this session time (negative: never)", -1.0, 1e7,
                     [](DaemonConfig& c, double v) { c.sim.stop_after_s = v; }));
    s.push_back(real("sim.garbage_after_s", "-1.0",
                     "Fault test: deliver garbage frames after this session time (negative: never)", -1.0, 1e7,
                     [](DaemonConfig& c, double v) { c.sim.garbage_after_s = v; }));
    s.push_back(
        real("sim.hang_after_s", "-1.0",
             "Fault test: the camera driver blocks once, past every timeout, after this session time (negative: never)",
             -1.0, 1e7, [](DaemonConfig& c, double v) { c.sim.hang_after_s = v; }));
    s.push_back(real("sim.hang_duration_s", "2.0", "Fault test: how long that block lasts", 0.0, 60.0,
                     [](DaemonConfig& c, double v) { c.sim.hang_duration_s = v; }));
    s.push_back(
        path_key("sim.unplug_file",
                 "Test and commissioning aid: while this file exists the simulated camera is unplugged (reads fail, "
                 "reopening fails); once it is removed a reopen succeeds. Empty: never",
                 [](DaemonConfig& c, const std::string& v) { c.sim.unplug_file = v; }));
    s.push_back(real("sim.cough_at_s", "-1.0", "Event: the patient coughs at this session time (negative: never)", -1.0,
                     1e7, [](DaemonConfig& c, double v) { c.sim.cough_at_s = v; }));
    s.push_back(real("sim.cough_mm", "12.0", "Event: how far the surface jumps in the cough", 0.0, 50.0,
                     [](DaemonConfig& c, double v) { c.sim.cough_mm = v; }));
    s.push_back(real("sim.switch_breathing_after_s", "-1.0",
                     "Event: thorax and abdomen amplitudes swap at this session time (negative: never)", -1.0, 1e7,
                     [](DaemonConfig& c, double v) { c.sim.switch_breathing_after_s = v; }));
    s.push_back(real("sim.couch_shift_after_s", "-1.0",
                     "Event: the couch goes down at this session time (negative: never)", -1.0, 1e7,
                     [](DaemonConfig& c, double v) { c.sim.couch_shift_after_s = v; }));
    s.push_back(real("sim.couch_shift_mm", "10.0", "Event: how far the couch goes down", -100.0, 100.0,
                     [](DaemonConfig& c, double v) { c.sim.couch_shift_mm = v; }));
    // [sim] ToF raw samples and distance error
    s.push_back(boolean("sim.raw_phase", "false",
                        "Render the four raw correlation samples per pixel and decode them with core's ToF decode",
                        [](DaemonConfig& c, bool v) { c.sim.raw_phase = v; }));
    s.push_back(real("sim.modulation_hz", "20000000.0",
                     "Modulation frequency of the raw samples (range c / 2f: 7.49 m at 20 MHz)", 1e6, 200e6,
                     [](DaemonConfig& c, double v) { c.sim.modulation_hz = v; }));
    s.push_back(
        real("sim.intensity_bias_mm", "0.0",
             "Scale of the simulated intensity-related distance error (0: none; respgate-calibrate --simulate uses 30)",
             0.0, 200.0, [](DaemonConfig& c, double v) { c.sim.intensity_bias_mm = v; }));
    // [pipeline]
    s.push_back(
        integer("pipeline.min_amplitude", "40", "Pixels with a lower amplitude are invalid", 0, 65535,
                [](DaemonConfig& c, std::int64_t v) { c.pipeline.min_amplitude = static_cast<std::uint16_t>(v); }));
    s.push_back(choice("pipeline.head_direction", "auto",
                       "Where the patient's head lies in the image; auto: found from the body's shape (neck narrower "
                       "than the thighs), "
                       "image_top when the shape cannot tell",
                       {"auto", "image_top", "image_bottom", "image_left", "image_right"},
                       [](DaemonConfig& c, const std::string& v) { c.pipeline.segmentation.head = parse_head(v); }));
    s.push_back(real("pipeline.patient_min_height_mm", "30.0", "Points this far above the couch belong to the patient",
                     5.0, 200.0, [](DaemonConfig& c, double v) { c.pipeline.segmentation.min_height_mm = v; }));
    // The distance calibration file, loaded and validated here.
    s.push_back(
        {"pipeline.calibration_file", "\"\"",
         "Distance calibration file written by respgate-calibrate (empty: no calibration); a file that cannot be "
         "loaded, or is for another image size, refuses the configuration",
         [](const toml::node& n, DaemonConfig& c) -> std::string {
           if (!n.is_string()) return "expected a string, got " + type_name(n);
           const std::string path = n.as_string()->get();
           c.calibration_file = path;
           c.pipeline.calibration.reset();
           if (path.empty()) return {};
           std::string why;
           auto cal = load_distance_calibration(path, why);
           if (!cal) return "cannot use calibration file \"" + path + "\": " + why;
           c.pipeline.calibration = std::make_shared<const DistanceCalibration>(std::move(*cal));
           return {};
         }});
    // [regions] (the custom regions, [[regions.custom]], are read by read_custom_regions)
    s.push_back(choice("regions.layout", "halves",
                       "How the torso is divided: two halves (thorax, abdomen), a grid of grid_rows x grid_cols "
                       "(\"r<row>c<col>\", row 0 at the head end), or the [[regions.custom]] tables",
                       {"halves", "grid", "custom"}, [](DaemonConfig& c, const std::string& v) {
                         c.pipeline.segmentation.layout.kind = v == "grid"     ? RegionLayoutKind::kGrid
                                                               : v == "custom" ? RegionLayoutKind::kCustom
                                                                               : RegionLayoutKind::kHalves;
                       }));
    s.push_back(integer(
        "regions.grid_rows", "2", "Grid layout: rows along the body (rows x cols at most 16)", 1, kMaxRegions,
        [](DaemonConfig& c, std::int64_t v) { c.pipeline.segmentation.layout.grid_rows = static_cast<int>(v); }));
    s.push_back(integer(
        "regions.grid_cols", "1", "Grid layout: columns across the body (rows x cols at most 16)", 1, kMaxRegions,
        [](DaemonConfig& c, std::int64_t v) { c.pipeline.segmentation.layout.grid_cols = static_cast<int>(v); }));
    // [analysis]
    s.push_back(real("analysis.energy_window_s", "5.0",
                     "Breathing type: the regions' energies are summed over this long; the type is unknown before", 2.0,
                     120.0, [](DaemonConfig& c, double v) { c.pipeline.analysis.energy_window_s = v; }));
    s.push_back(real("analysis.lambda", "0.7",
                     "Breathing type: abdominal when the abdominal share of the energy exceeds this", 0.0, 1.0,
                     [](DaemonConfig& c, double v) { c.pipeline.analysis.lambda = v; }));
    // [filters] Depth filters before the point cloud; defaults and why: core/filters/filter_chain.hpp.
    s.push_back(
        choice("filters.binning", "auto",
               "Pixel binning before the filters: auto bins 2x2 above 320x240 pixels (core/filters/binning.hpp)",
               {"auto", "1", "2", "3", "4"}, [](DaemonConfig& c, const std::string& v) {
                 c.pipeline.filters.binning.factor = v == "auto" ? BinningParams::kAuto : std::stoi(v);
               }));
    s.push_back(real("filters.binning_edge_mm", "30.0",
                     "Binning: a block whose valid depths spread more than this is invalid (an occluding edge)", 0.0,
                     1000.0, [](DaemonConfig& c, double v) { c.pipeline.filters.binning.edge_mm = v; }));
    s.push_back(boolean("filters.mask_enabled", "true", "Invalid-pixel mask: dark, saturated and out-of-range pixels",
                        [](DaemonConfig& c, bool v) { c.pipeline.filters.mask.enabled = v; }));
    s.push_back(integer("filters.mask_min_amplitude", "40", "Mask: pixels with a lower amplitude are invalid", 0, 65535,
                        [](DaemonConfig& c, std::int64_t v) {
                          c.pipeline.filters.mask.min_amplitude = static_cast<std::uint16_t>(v);
                        }));
    s.push_back(integer("filters.mask_saturation_amplitude", "65535",
                        "Mask: pixels with this amplitude or more are saturated, invalid", 1, 65535,
                        [](DaemonConfig& c, std::int64_t v) {
                          c.pipeline.filters.mask.saturation_amplitude = static_cast<std::uint16_t>(v);
                        }));
    s.push_back(real("filters.mask_min_depth_mm", "100.0", "Mask: nearer pixels are invalid (radial distance)", 0.0,
                     16000.0, [](DaemonConfig& c, double v) { c.pipeline.filters.mask.min_depth_mm = v; }));
    s.push_back(real("filters.mask_max_depth_mm", "7500.0", "Mask: farther pixels are invalid (radial distance)", 1.0,
                     16384.0, [](DaemonConfig& c, double v) { c.pipeline.filters.mask.max_depth_mm = v; }));
    s.push_back(boolean(
        "filters.variance_enabled", "true",
        "Temporal-variance filter: pixels whose depth varies too much over the last frames (flying pixels) are invalid",
        [](DaemonConfig& c, bool v) { c.pipeline.filters.temporal_variance.enabled = v; }));
    s.push_back(integer(
        "filters.variance_frames", "8", "Temporal variance: window, frames", 2, 64,
        [](DaemonConfig& c, std::int64_t v) { c.pipeline.filters.temporal_variance.frames = static_cast<int>(v); }));
    s.push_back(
        integer("filters.variance_min_samples", "3",
                "Temporal variance: a pixel with fewer valid samples in the window passes (at most variance_frames)", 2,
                64, [](DaemonConfig& c, std::int64_t v) {
                  c.pipeline.filters.temporal_variance.min_samples = static_cast<int>(v);
                }));
    s.push_back(
        choice("filters.variance_mode", "relative",
               "Temporal variance: threshold relative to the expected noise at the pixel's amplitude, or absolute",
               {"relative", "absolute"}, [](DaemonConfig& c, const std::string& v) {
                 c.pipeline.filters.temporal_variance.mode =
                     v == "absolute" ? VarianceThreshold::kAbsolute : VarianceThreshold::kRelative;
               }));
    s.push_back(
        real("filters.variance_relative_threshold", "16.0",
             "Temporal variance, relative: invalid when the variance exceeds this many times sigma(amplitude)^2", 1.0,
             1000.0, [](DaemonConfig& c, double v) { c.pipeline.filters.temporal_variance.relative_threshold = v; }));
    s.push_back(real(
        "filters.variance_absolute_mm2", "400.0", "Temporal variance, absolute: invalid above this variance, mm^2",
        0.01, 1e6, [](DaemonConfig& c, double v) { c.pipeline.filters.temporal_variance.absolute_threshold_mm2 = v; }));
    s.push_back(real(
        "filters.noise_sigma_mm", "6.0",
        "Noise model: depth noise sigma at noise_ref_amplitude (sigma falls as 1/amplitude); measure it per camera",
        0.01, 100.0,
        [](DaemonConfig& c, double v) { c.pipeline.filters.temporal_variance.noise.sigma_mm_at_ref = v; }));
    s.push_back(real("filters.noise_ref_amplitude", "3000.0",
                     "Noise model: the amplitude where noise_sigma_mm was measured", 1.0, 65535.0,
                     [](DaemonConfig& c, double v) { c.pipeline.filters.temporal_variance.noise.ref_amplitude = v; }));
    s.push_back(boolean("filters.mean_enabled", "true",
                        "Edge-preserving mean of the depth over a (2 radius + 1)^2 window",
                        [](DaemonConfig& c, bool v) { c.pipeline.filters.mean.enabled = v; }));
    s.push_back(integer("filters.mean_radius", "2", "Mean: window radius, pixels (2: 5x5)", 1, 7,
                        [](DaemonConfig& c, std::int64_t v) { c.pipeline.filters.mean.radius = static_cast<int>(v); }));
    s.push_back(real("filters.mean_edge_mm", "30.0",
                     "Mean: neighbours differing by more are across an edge and left out", 0.0, 1000.0,
                     [](DaemonConfig& c, double v) { c.pipeline.filters.mean.edge_mm = v; }));
    s.push_back(boolean("filters.bilateral_enabled", "false", "Bilateral filter of the depth",
                        [](DaemonConfig& c, bool v) { c.pipeline.filters.bilateral.enabled = v; }));
    s.push_back(
        integer("filters.bilateral_radius", "2", "Bilateral: window radius, pixels (2: 5x5)", 1, 7,
                [](DaemonConfig& c, std::int64_t v) { c.pipeline.filters.bilateral.radius = static_cast<int>(v); }));
    s.push_back(real("filters.bilateral_sigma_spatial_px", "1.5", "Bilateral: spatial sigma, pixels", 0.1, 10.0,
                     [](DaemonConfig& c, double v) { c.pipeline.filters.bilateral.sigma_spatial_px = v; }));
    s.push_back(real("filters.bilateral_sigma_range_mm", "12.0", "Bilateral: range sigma, mm", 0.1, 1000.0,
                     [](DaemonConfig& c, double v) { c.pipeline.filters.bilateral.sigma_range_mm = v; }));
    s.push_back(
        boolean("filters.average_enabled", "false",
                "Temporal average of the depth over the last frames (delays the signals by (frames - 1) / 2 frames)",
                [](DaemonConfig& c, bool v) { c.pipeline.filters.temporal_average.enabled = v; }));
    s.push_back(integer(
        "filters.average_frames", "4", "Temporal average: window, frames", 1, 64,
        [](DaemonConfig& c, std::int64_t v) { c.pipeline.filters.temporal_average.frames = static_cast<int>(v); }));
    s.push_back(
        real("filters.average_reset_mm", "50.0",
             "Temporal average: a pixel further than this from its average restarts from its current depth (0: never)",
             0.0, 10000.0, [](DaemonConfig& c, double v) { c.pipeline.filters.temporal_average.reset_mm = v; }));
    // [gate]
    s.push_back(text("gate.region", "abdomen",
                     "Region whose signal gates the beam: one of the layout's region names (halves: \"thorax\", "
                     "\"abdomen\"; grid: \"r<row>c<col>\"; custom: the names given), or \"auto\": the region with the "
                     "most breathing energy, changed only while the beam is held",
                     kRegionNameCapacity - 1, [](DaemonConfig& c, const std::string& v) { c.gate_region = v; }));
    s.push_back(choice("gate.quantity", "displacement_mm", "Signal of that region", {"displacement_mm", "volume_ml"},
                       [](DaemonConfig& c, const std::string& v) {
                         c.pipeline.gate.quantity =
                             v == "volume_ml" ? GatingQuantity::kVolume : GatingQuantity::kDisplacement;
                       }));
    s.push_back(real("gate.window_lower", "-1.0",
                     "Lower edge of the beam window, relative to the end-exhale baseline (mm or ml)", -1000.0, 1000.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.window_lower = v; }));
    s.push_back(real("gate.window_upper", "2.5",
                     "Upper edge of the beam window, relative to the end-exhale baseline (mm or ml)", -1000.0, 1000.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.window_upper = v; }));
    s.push_back(choice("gate.mode", "amplitude",
                       "Amplitude (displacement) gating, phase gating, or breath-hold gating (DIBH: the beam while the "
                       "surrogate holds settled in the breath-hold band)",
                       {"amplitude", "phase", "breath_hold"},
                       [](DaemonConfig& c, const std::string& v) { c.pipeline.gate.mode = gate_mode_from_name(v); }));
    add_breath_hold_keys(s);
    s.push_back(choice("gate.window_unit", "signal",
                       "Unit of the amplitude window: the signal's own (mm or ml) or percent of the recent amplitude",
                       {"signal", "percent"}, [](DaemonConfig& c, const std::string& v) {
                         c.pipeline.gate.window_unit =
                             v == "percent" ? WindowUnit::kPercentOfAmplitude : WindowUnit::kSignal;
                       }));
    s.push_back(
        real("gate.hysteresis", "0.2",
             "At the window edges: entering needs the window shrunk by this, leaving it widened by this (window unit)",
             0.0, 100.0, [](DaemonConfig& c, double v) { c.pipeline.gate.hysteresis = v; }));
    s.push_back(real("gate.phase_lower", "0.35", "Phase window, lower edge (0 = end of inhale, as in 4-D CT)", 0.0, 1.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.phase_lower = v; }));
    s.push_back(real("gate.phase_upper", "0.65",
                     "Phase window, upper edge (lower > upper: a window across end of inhale)", 0.0, 1.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.phase_upper = v; }));
    s.push_back(real(
        "gate.max_baseline_drift", "3.0",
        "The end-exhale baseline may move this far from where tracking started (signal units; more: baseline_drift)",
        0.1, 1000.0, [](DaemonConfig& c, double v) { c.pipeline.gate.max_baseline_drift = v; }));
    s.push_back(real("gate.prediction_horizon_ms", "0.0",
                     "Decide on the surrogate predicted this far ahead: the LINAC's beam-on delay (0: no prediction)",
                     0.0, 500.0, [](DaemonConfig& c, double v) { c.pipeline.gate.prediction_horizon_s = v * 1e-3; }));
    s.push_back(
        real("gate.min_cycle_amplitude", "0.3",
             "Smaller swings are not breaths, whatever the noise (signal units; see gate.noise_amplitude_sigmas)", 0.01,
             1000.0, [](DaemonConfig& c, double v) { c.pipeline.gate.cycles.min_amplitude = v; }));
    s.push_back(real("gate.noise_amplitude_sigmas", "10.0",
                     "A breath must swing at least this many standard deviations of the surrogate's measured noise",
                     2.0, 100.0, [](DaemonConfig& c, double v) { c.pipeline.gate.cycles.noise_amplitude_sigmas = v; }));
    s.push_back(real("gate.noise_hysteresis_sigmas", "6.0",
                     "Extrema are confirmed by a fall or rise of at least this many noise standard deviations", 2.0,
                     100.0, [](DaemonConfig& c, double v) { c.pipeline.gate.cycles.noise_hysteresis_sigmas = v; }));
    s.push_back(integer("gate.required_regular_cycles", "3",
                        "Regular cycles needed before the beam may be on, at the start and after irregular breathing",
                        1, 20, [](DaemonConfig& c, std::int64_t v) {
                          c.pipeline.gate.periodicity.required_regular_cycles = static_cast<int>(v);
                        }));
    s.push_back(real("gate.max_period_deviation", "0.3",
                     "A cycle whose period departs more from the recent median is irregular (share)", 0.05, 2.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.max_period_deviation = v; }));
    s.push_back(real("gate.max_amplitude_deviation", "0.3",
                     "A cycle whose amplitude departs more from the recent median is irregular (share)", 0.05, 2.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.max_amplitude_deviation = v; }));
    s.push_back(
        real("gate.outlier_share", "0.5",
             "A sample this share of the amplitude off the cycle's expected course is irregular at once (a cough)", 0.1,
             5.0, [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.outlier_share = v; }));
    s.push_back(real("gate.outlier_noise_sigmas", "6.0",
                     "The outlier margin is at least this many standard deviations of the surrogate's noise", 2.0,
                     100.0, [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.noise_outlier_sigmas = v; }));
    s.push_back(
        real("gate.amplitude_noise_sigmas", "4.0",
             "A cycle's amplitude may depart from the reference by this many noise standard deviations at least", 0.0,
             100.0, [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.noise_deviation_sigmas = v; }));
    s.push_back(real("gate.phase_tolerance", "0.1",
                     "A sample is compared with the previous cycle within this share of a period around the same phase",
                     0.0, 0.5, [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.phase_tolerance = v; }));
    s.push_back(real("gate.phase_drift", "0.05",
                     "... widened by this share of the time since the cycle's rise (cycles stretch and shrink)", 0.0,
                     0.5, [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.phase_drift = v; }));
    s.push_back(real("gate.steepness_factor", "2.0",
                     "A sample that moved more than this many times the steepest move of a regular breath is "
                     "irregular at once (a cough, a jolt)",
                     1.2, 20.0, [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.steepness_factor = v; }));
    s.push_back(real("gate.steep_span_s", "0.25", "... the time over which a move is measured (seconds)", 0.05, 2.0,
                     [](DaemonConfig& c, double v) { c.pipeline.gate.periodicity.steep_span_s = v; }));
    s.push_back(integer("gate.cycles_after_odd_cycle", "1",
                        "Regular cycles that release the hold after one odd cycle (period or amplitude) in an "
                        "established pattern; anything else needs gate.required_regular_cycles",
                        1, 20, [](DaemonConfig& c, std::int64_t v) {
                          c.pipeline.gate.periodicity.cycles_after_odd_cycle = static_cast<int>(v);
                        }));
    s.push_back(integer(
        "gate.min_region_points", "200", "Fewer valid points in the gating region hold (low_quality)", 3, 1'000'000,
        [](DaemonConfig& c, std::int64_t v) { c.pipeline.gate.min_region_points = static_cast<std::uint32_t>(v); }));
    s.push_back(boolean("gate.arm_at_start", "false",
                        "Start armed; allowed only with source.kind = \"sim\" (demos and tests)",
                        [](DaemonConfig& c, bool v) { c.arm_at_start = v; }));
    // [limits] Clinical limits on the windows (core/gating/window_limits.hpp says why these defaults).
    s.push_back(real("limits.window_min_mm", "-5.0",
                     "Lowest lower edge of a displacement window (mm below the end-exhale baseline)", -100.0, 0.0,
                     [](DaemonConfig& c, double v) { c.limits.min_mm = v; }));
    s.push_back(real("limits.window_max_mm", "10.0",
                     "Highest upper edge of a displacement window (mm above the end-exhale baseline)", 0.0, 100.0,
                     [](DaemonConfig& c, double v) { c.limits.max_mm = v; }));
    s.push_back(real("limits.window_max_width_mm", "6.0", "Widest displacement window, mm", 0.1, 100.0,
                     [](DaemonConfig& c, double v) { c.limits.max_width_mm = v; }));
    s.push_back(real("limits.window_min_ml", "-300.0", "Lowest lower edge of a volume window (ml below the baseline)",
                     -10000.0, 0.0, [](DaemonConfig& c, double v) { c.limits.min_ml = v; }));
    s.push_back(real("limits.window_max_ml", "600.0", "Highest upper edge of a volume window (ml above the baseline)",
                     0.0, 10000.0, [](DaemonConfig& c, double v) { c.limits.max_ml = v; }));
    s.push_back(real("limits.window_max_width_ml", "400.0", "Widest volume window, ml", 1.0, 10000.0,
                     [](DaemonConfig& c, double v) { c.limits.max_width_ml = v; }));
    s.push_back(real("limits.window_min_percent", "-20.0",
                     "Lowest lower edge of a window in percent of the amplitude (gate.window_unit = \"percent\")",
                     -100.0, 0.0, [](DaemonConfig& c, double v) { c.limits.min_percent = v; }));
    s.push_back(real("limits.window_max_percent", "100.0", "Highest upper edge of a window in percent of the amplitude",
                     0.0, 200.0, [](DaemonConfig& c, double v) { c.limits.max_percent = v; }));
    s.push_back(real("limits.window_max_width_percent", "50.0", "Widest window in percent of the amplitude", 1.0, 200.0,
                     [](DaemonConfig& c, double v) { c.limits.max_width_percent = v; }));
    s.push_back(real("limits.phase_max_width", "0.5", "Widest phase window, share of the cycle", 0.05, 1.0,
                     [](DaemonConfig& c, double v) { c.limits.phase_max_width = v; }));
    s.push_back(real("limits.breath_hold_min_mm", "3.0",
                     "Lowest lower edge of a breath-hold band (mm above the end-exhale baseline)", 0.0, 100.0,
                     [](DaemonConfig& c, double v) { c.limits.breath_hold_min_mm = v; }));
    s.push_back(real("limits.breath_hold_max_mm", "30.0",
                     "Highest upper edge of a breath-hold band (mm above the end-exhale baseline)", 0.0, 200.0,
                     [](DaemonConfig& c, double v) { c.limits.breath_hold_max_mm = v; }));
    s.push_back(real("limits.breath_hold_max_width_mm", "8.0", "Widest breath-hold band, mm", 0.1, 100.0,
                     [](DaemonConfig& c, double v) { c.limits.breath_hold_max_width_mm = v; }));
    s.push_back(real("limits.breath_hold_min_ml", "180.0", "Lowest lower edge of a breath-hold band in volume (ml)",
                     0.0, 10000.0, [](DaemonConfig& c, double v) { c.limits.breath_hold_min_ml = v; }));
    s.push_back(real("limits.breath_hold_max_ml", "1800.0", "Highest upper edge of a breath-hold band in volume (ml)",
                     0.0, 20000.0, [](DaemonConfig& c, double v) { c.limits.breath_hold_max_ml = v; }));
    s.push_back(real("limits.breath_hold_max_width_ml", "480.0", "Widest breath-hold band in volume, ml", 1.0, 10000.0,
                     [](DaemonConfig& c, double v) { c.limits.breath_hold_max_width_ml = v; }));
    // [commands]
    s.push_back(
        real("commands.rate_per_s", "10.0",
             "Commands one issuer may send per second on average; beyond, they are dropped unanswered and counted", 0.1,
             1000.0, [](DaemonConfig& c, double v) { c.command_rate_per_s = v; }));
    s.push_back(integer("commands.burst", "20", "Commands one issuer may send at once before its rate limit applies", 1,
                        1000, [](DaemonConfig& c, std::int64_t v) { c.command_burst = static_cast<int>(v); }));
    // [security]
    s.push_back(boolean("security.development_setup", "false",
                        "Allow running without DDS Security even under --require-security (the systemd unit): "
                        "a development or test bench only, never beside a patient; logged as a warning",
                        [](DaemonConfig& c, bool v) { c.security_development_setup = v; }));
    return s;
  }();
  return specs;
}

// [[regions.custom]]: one table per region. Errors name "regions.custom[i].<key>".
constexpr const char* kCustomRegionsKey = "regions.custom";

void read_custom_regions(const toml::node& node, DaemonConfig& config, std::vector<ConfigError>& errors) {
  const std::string key = kCustomRegionsKey;
  const toml::array* array = node.as_array();
  if (!array || !array->is_array_of_tables()) {
    errors.push_back({key, "expected an array of tables, one [[regions.custom]] per region, got " + type_name(node)});
    return;
  }
  if (array->size() > static_cast<std::size_t>(kMaxRegions)) {
    errors.push_back({key, std::to_string(array->size()) + " regions, at most " + std::to_string(kMaxRegions)});
    return;
  }
  auto& custom = config.pipeline.segmentation.layout.custom;
  custom.clear();
  for (std::size_t i = 0; i < array->size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    const toml::table& t = *array->get(i)->as_table();
    CustomRegion region;
    bool ok = true, have_name = false;
    bool have[4] = {false, false, false, false};
    const char* bound_keys[4] = {"along_min", "along_max", "across_min", "across_max"};
    double* bounds[4] = {&region.along_min, &region.along_max, &region.across_min, &region.across_max};
    for (auto&& [k, v] : t) {
      const std::string sub = std::string(k.str());
      const std::string full = item + "." + sub;
      if (sub == "name") {
        if (!v.is_string()) {
          errors.push_back({full, "expected a string, got " + type_name(v)});
          ok = false;
          continue;
        }
        const std::string name = v.as_string()->get();
        std::string reason;
        if (name.empty() || name.size() >= kRegionNameCapacity)
          reason = "must be 1 to " + std::to_string(kRegionNameCapacity - 1) + " characters";
        for (const char ch : name)
          if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
            reason = "\"" + name + "\" may contain only letters, digits, '-', '_' and '.'";
        for (const auto& other : custom)
          if (other.name == name) reason = "\"" + name + "\" is already the name of another region";
        if (!reason.empty()) {
          errors.push_back({full, reason});
          ok = false;
          continue;
        }
        region.name = name;
        have_name = true;
      } else if (sub == "unit") {
        if (!v.is_string() || (v.as_string()->get() != "fraction" && v.as_string()->get() != "mm")) {
          errors.push_back({full, "expected \"fraction\" or \"mm\""});
          ok = false;
          continue;
        }
        region.unit = v.as_string()->get() == "mm" ? RegionUnit::kMillimetres : RegionUnit::kFraction;
      } else {
        int b = 0;
        while (b < 4 && sub != bound_keys[b]) ++b;
        if (b == 4) {
          errors.push_back(
              {full, "unknown key (a custom region has name, unit, along_min, along_max, across_min, across_max)"});
          ok = false;
          continue;
        }
        if (!v.is_number()) {
          errors.push_back({full, "expected a number, got " + type_name(v)});
          ok = false;
          continue;
        }
        const double x = v.is_integer() ? static_cast<double>(v.as_integer()->get()) : v.as_floating_point()->get();
        if (!std::isfinite(x)) {
          errors.push_back({full, "expected a finite number, got " + show(x)});
          ok = false;
          continue;
        }
        *bounds[b] = x;
        have[b] = true;
      }
    }
    if (!have_name && ok) {
      errors.push_back({item + ".name", "missing: every custom region needs a name"});
      ok = false;
    }
    for (int b = 0; b < 4 && ok; ++b)
      if (!have[b]) {
        errors.push_back({item + "." + bound_keys[b],
                          "missing: a custom region needs along_min, along_max, across_min and across_max"});
        ok = false;
      }
    if (!ok) continue;
    const bool fraction = region.unit == RegionUnit::kFraction;
    const double lo = fraction ? 0.0 : -3000.0, hi = fraction ? 1.0 : 3000.0;
    for (int b = 0; b < 4 && ok; ++b)
      if (*bounds[b] < lo || *bounds[b] > hi) {
        errors.push_back({item + "." + bound_keys[b], "value " + show(*bounds[b]) + " is outside [" + show(lo) + ", " +
                                                          show(hi) + "]" +
                                                          (fraction ? " (unit = \"fraction\")" : " (mm)")});
        ok = false;
      }
    for (int b = 0; b < 4 && ok; b += 2)
      if (!(*bounds[b] < *bounds[b + 1])) {
        errors.push_back({item + "." + bound_keys[b + 1], "must be greater than " + std::string(bound_keys[b]) + " (" +
                                                              show(*bounds[b]) + "), got " + show(*bounds[b + 1])});
        ok = false;
      }
    if (ok) custom.push_back(region);
  }
}

void walk(const toml::table& table, const std::string& prefix, DaemonConfig& config, std::vector<ConfigError>& errors) {
  for (auto&& [k, node] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (key == kCustomRegionsKey) {  // the only array of tables
      read_custom_regions(node, config, errors);
      continue;
    }
    if (const toml::table* sub = node.as_table()) {
      walk(*sub, key, config, errors);
      continue;
    }
    const KeySpec* spec = nullptr;
    for (const auto& s : key_specs())
      if (s.key == key) spec = &s;
    if (!spec) {
      errors.push_back({key, "unknown key (respgated --print-config lists every key)"});
      continue;
    }
    if (std::string reason = spec->apply(node, config); !reason.empty()) errors.push_back({key, reason});
  }
}

// The configured breath-hold band in breath-hold mode: lower < upper, within the clinical
// limits. In the other modes it is not used until a command sets a band (checked then) or a
// reference hold does (within the limits).
void check_breath_hold_band(const DaemonConfig& c, std::vector<ConfigError>& errors) {
  if (c.pipeline.gate.mode != GateMode::kBreathHold) return;
  const BreathHoldParams& b = c.pipeline.gate.breath_hold;
  if (!(b.lower < b.upper)) {
    errors.push_back({"gate.breath_hold_upper",
                      "must be greater than gate.breath_hold_lower (" + show(b.lower) + "), got " + show(b.upper)});
    return;
  }
  const WindowLimit l = check_breath_hold_band_limits(b.lower, b.upper, c.pipeline.gate.quantity, c.limits);
  if (l != WindowLimit::kNone)
    errors.push_back(
        {l == WindowLimit::kBreathHoldMinMm || l == WindowLimit::kBreathHoldMinMl ? "gate.breath_hold_lower"
                                                                                  : "gate.breath_hold_upper",
         "breath-hold band [" + show(b.lower) + ", " + show(b.upper) + "] is " + describe_window_limit(l, c.limits)});
}

void check_consistency(DaemonConfig& c, std::vector<ConfigError>& errors) {
  if (c.pipeline.gate.phase_lower == c.pipeline.gate.phase_upper)
    errors.push_back({"gate.phase_upper", "must differ from gate.phase_lower (an empty phase window)"});
  if (!(c.pipeline.gate.window_lower < c.pipeline.gate.window_upper))
    errors.push_back({"gate.window_upper", "must be greater than gate.window_lower (" +
                                               show(c.pipeline.gate.window_lower) + "), got " +
                                               show(c.pipeline.gate.window_upper)});
  // The windows within the clinical limits, for the configured surrogate and unit.
  if (c.pipeline.gate.window_lower < c.pipeline.gate.window_upper) {
    const WindowLimit l =
        check_amplitude_window_limits(c.pipeline.gate.window_lower, c.pipeline.gate.window_upper,
                                      c.pipeline.gate.quantity, c.pipeline.gate.window_unit, c.limits);
    if (l != WindowLimit::kNone)
      errors.push_back({l == WindowLimit::kMinMm || l == WindowLimit::kMinMl || l == WindowLimit::kMinPercent
                            ? "gate.window_lower"
                            : "gate.window_upper",
                        "window [" + show(c.pipeline.gate.window_lower) + ", " + show(c.pipeline.gate.window_upper) +
                            "] is " + describe_window_limit(l, c.limits)});
  }
  if (c.pipeline.gate.phase_lower != c.pipeline.gate.phase_upper) {
    const WindowLimit l = check_phase_window_limits(c.pipeline.gate.phase_lower, c.pipeline.gate.phase_upper, c.limits);
    if (l != WindowLimit::kNone)
      errors.push_back({"gate.phase_upper", "phase window [" + show(c.pipeline.gate.phase_lower) + ", " +
                                                show(c.pipeline.gate.phase_upper) + "] is " +
                                                describe_window_limit(l, c.limits)});
  }
  check_breath_hold_band(c, errors);
  if (c.arm_at_start && !is_test_source(c.source_kind))
    errors.push_back(
        {"gate.arm_at_start",
         "allowed only with the simulated or replayed source; a clinical source is armed by the operator"});
  // A replay needs its file, and only a replay has one.
  const auto refused = [&](const char* key) {
    return std::any_of(errors.begin(), errors.end(), [&](const ConfigError& e) { return e.key == key; });
  };
  if (c.source_kind == SourceKind::kUvc && c.usb.vendor_id == 0 && c.usb.product_id == 0 && !refused("usb.camera_id"))
    errors.push_back({"usb.camera_id", "source.kind = \"uvc\" needs the camera's \"vvvv:pppp\" (respgatectl devices)"});
  if (c.source_kind == SourceKind::kUvc && c.usb.layout != "z16" && c.usb.format_guid.empty() &&
      !refused("usb.format_guid"))
    errors.push_back({"usb.format_guid", "usb.layout = \"" + c.usb.layout +
                                             "\" needs the camera's format GUID: UVC defines one only for z16"});
  if (c.source_kind == SourceKind::kReplay && c.replay_file.empty())
    errors.push_back({"source.replay_file", "source.kind = \"replay\" needs the session file to play"});
  if (c.source_kind != SourceKind::kReplay && !c.replay_file.empty())
    errors.push_back({"source.replay_file", "a session file is given, but source.kind is not \"replay\""});

  // The layout, then the gating region by name against its region names.
  RegionLayout& layout = c.pipeline.segmentation.layout;
  if (layout.kind != RegionLayoutKind::kCustom && !layout.custom.empty())
    errors.push_back({kCustomRegionsKey, "custom regions are given, but regions.layout is not \"custom\""});
  bool layout_ok = true;
  if (layout.kind == RegionLayoutKind::kCustom && layout.custom.empty()) {
    // Only when no [[regions.custom]] table was refused already (that one is named).
    bool custom_error = false;
    for (const auto& e : errors) custom_error = custom_error || e.key.rfind(kCustomRegionsKey, 0) == 0;
    if (!custom_error)
      errors.push_back({kCustomRegionsKey, "regions.layout = \"custom\" needs at least one [[regions.custom]] table"});
    layout_ok = false;
  }
  if (layout.kind == RegionLayoutKind::kGrid && layout.grid_rows * layout.grid_cols > kMaxRegions) {
    errors.push_back({"regions.grid_cols", "a grid of " + std::to_string(layout.grid_rows) + " x " +
                                               std::to_string(layout.grid_cols) + " has more than " +
                                               std::to_string(kMaxRegions) + " regions"});
    layout_ok = false;
  }
  if (layout_ok) {
    if (const std::string why = validate_layout(layout); !why.empty()) {
      errors.push_back({"regions.layout", why});
    } else {
      const std::vector<std::string> names = layout_region_names(layout);
      std::string list;
      int index = -1;
      for (std::size_t i = 0; i < names.size(); ++i) {
        list += (list.empty() ? "" : ", ") + ("\"" + names[i] + "\"");
        if (names[i] == c.gate_region) index = static_cast<int>(i);
      }
      if (c.gate_region == "auto") {
        // The region with the most breathing energy; until that is known, the default's.
        c.pipeline.auto_surrogate = true;
        c.pipeline.gate.region_index = std::max(0, std::min(1, static_cast<int>(names.size()) - 1));
        c.pipeline.gate_region_name.clear();
      } else if (index < 0) {
        errors.push_back({"gate.region", "\"" + c.gate_region + "\" is not one of " + list +
                                             ", or \"auto\" (the regions of regions.layout)"});
      } else {
        c.pipeline.gate.region_index = index;
        c.pipeline.gate_region_name = c.gate_region;
      }
    }
  }
  c.sim.depth_unit_mm = 0.25f;
  if (c.sim_breathing == "breath_hold") c.sim.waveform = breath_hold_phantom(c);
  // Keys that only make sense together (each is range-checked on its own above).
  if (const std::string why = c.pipeline.filters.check(); !why.empty()) errors.push_back({"filters", why});
  // The calibration and the intrinsics file must be for the camera's image size: the
  // simulator's is known here (other sources' when they are opened).
  if (c.source_kind == SourceKind::kSim) {
    CameraIntrinsics sim_camera;
    sim_camera.width = c.sim.width;
    sim_camera.height = c.sim.height;
    for (ConfigError& error : check_config_for_camera(c, sim_camera)) errors.push_back(std::move(error));
  }
}

}  // namespace

std::optional<ConfigError> check_calibration_for_camera(const DaemonConfig& cfg, const CameraIntrinsics& camera) {
  std::string why;
  if (calibration_fits_camera(cfg.pipeline, camera, why)) return std::nullopt;
  return ConfigError{"pipeline.calibration_file",
                     "calibration file \"" + cfg.calibration_file + "\" does not fit the camera: " + why};
}

std::optional<ConfigError> check_intrinsics_for_camera(const DaemonConfig& cfg, const CameraIntrinsics& camera) {
  if (!cfg.camera_intrinsics) return std::nullopt;
  const CameraIntrinsics& file = *cfg.camera_intrinsics;
  if (file.width == camera.width && file.height == camera.height) return std::nullopt;
  return ConfigError{"camera.intrinsics_file", "intrinsics file \"" + cfg.intrinsics_file +
                                                   "\" does not fit the camera: the intrinsics are for " +
                                                   std::to_string(file.width) + "x" + std::to_string(file.height) +
                                                   " pixels, the camera has " + std::to_string(camera.width) + "x" +
                                                   std::to_string(camera.height)};
}

std::vector<ConfigError> check_config_for_camera(const DaemonConfig& cfg, const CameraIntrinsics& camera) {
  std::vector<ConfigError> errors;
  if (auto error = check_intrinsics_for_camera(cfg, camera)) errors.push_back(std::move(*error));
  if (auto error = check_calibration_for_camera(cfg, camera)) errors.push_back(std::move(*error));
  return errors;
}

CameraIntrinsics camera_model(const DaemonConfig& cfg, const CameraIntrinsics& source_camera) {
  return cfg.camera_intrinsics.value_or(source_camera);
}

// The default (halves) layout's names; the configured layout's: layout_region_names().
const std::vector<std::string>& region_names_by_index() {
  static const std::vector<std::string> names = {"thorax", "abdomen"};
  return names;
}

std::string ConfigResult::describe_errors(const std::string& origin) const {
  std::string out;
  for (const auto& e : errors) out += origin + ": " + (e.key.empty() ? "" : e.key + ": ") + e.message + "\n";
  return out;
}

ConfigResult parse_config(const std::string& toml_text, const std::string& origin) {
  ConfigResult result;
  toml::table table;
  try {
    table = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << "line " << e.source().begin.line << ", column " << e.source().begin.column << ": " << e.description();
    result.errors.push_back({"", msg.str()});
    return result;
  }
  walk(table, "", result.config, result.errors);
  check_consistency(result.config, result.errors);
  if (!result.ok()) result.config = DaemonConfig{};  // nothing half-applied
  return result;
}

ConfigResult load_config_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ConfigResult r;
    r.errors.push_back({"", "cannot read the file"});
    return r;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path);
}

std::vector<std::string> keys_whose_default_differs() {
  std::vector<std::string> differ;
  const ConfigResult defaults = parse_config("", "<defaults>");
  for (const auto& s : key_specs()) {
    const auto dot = s.key.find('.');
    // Appended, not "[" + s.key.substr(...) + ...: GCC 12 at -O3 inlines operator+(const char*,
    // string&&) into a memcpy it wrongly believes may overlap (a known false -Wrestrict).
    std::string text = "[";
    text += s.key.substr(0, dot);
    text += "]\n";
    text += s.key.substr(dot + 1);
    text += " = ";
    text += s.default_toml;
    text += "\n";
    const ConfigResult one = parse_config(text, "<" + s.key + ">");
    if (!one.ok() || !(one.config == defaults.config)) differ.push_back(s.key);
  }
  return differ;
}

std::size_t config_key_count() { return key_specs().size(); }

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const auto& s : key_specs()) keys.push_back(s.key);
  return keys;
}

std::string default_config_toml() {
  std::string out = "# respgated configuration: every key with its default. Remove what you do not change.\n";
  std::string section;
  for (const auto& s : key_specs()) {
    const auto dot = s.key.find('.');
    const std::string sec = s.key.substr(0, dot);
    if (sec != section) {
      out += "\n[" + sec + "]\n";
      section = sec;
    }
    out += "# " + s.doc + "\n" + s.key.substr(dot + 1) + " = " + s.default_toml + "\n";
  }
  // The custom regions: an array of tables, none by default.
  out +=
      "\n# With regions.layout = \"custom\": one table per region, in the session's order. Boxes in body\n"
      "# coordinates relative to the torso. unit = \"fraction\" (default): along 0 (head end of the torso)\n"
      "# .. 1 (feet end), across 0 (the rho1_min side) .. 1 (the rho1_max side); unit = \"mm\": along in mm\n"
      "# from the torso's head end towards the feet, across in mm from the torso's midline along rho1\n"
      "# (rho1 = up x head direction: the patient's right when supine, head first).\n"
      "# [[regions.custom]]\n"
      "# name = \"sternum\"\n"
      "# unit = \"fraction\"\n"
      "# along_min = 0.0\n"
      "# along_max = 0.4\n"
      "# across_min = 0.3\n"
      "# across_max = 0.7\n";
  return out;
}

const char* source_kind_name(SourceKind kind) {
  switch (kind) {
    case SourceKind::kSim: return "sim";
    case SourceKind::kReplay: return "replay";
    case SourceKind::kUvc: return "uvc";
  }
  return "unknown";
}

}  // namespace respgate
