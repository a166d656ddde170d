#pragma once
// The simulated breathing phantom: the embedded default frame source, with ground truth.
//
// Scene, in couch ("world") coordinates, mm:
//   X along the body, head towards +X; Y across the couch; Z up (right-handed).
//   Origin on the couch top, vertically under the camera centre.
//   Floor at Z = -1100. Couch top at Z = 0, |Y| <= 265, X in [-1600, 900].
//   Supine patient: torso from X = +330 (shoulders) to X = -270 (pelvis), elliptic cross
//   section 360 mm wide (|Y| <= 180), about 225 mm high over the thorax and 205 mm over the
//   abdomen, its ends rounded off (from X = 280 up to X = 370, from X = -230 down to -330);
//   neck and head beyond the shoulders (X > 330), two thighs beyond the pelvis (X < -270),
//   both lower than the torso.
//   Thorax = X in [30, 330] (head half of the torso), abdomen = X in [-270, 30] (feet half).
//   Each half rises by its own breathing displacement d: a smooth bump, sin^2 along X over
//   the half (crest at X = 180 resp. X = -120), scaled across by the ellipse profile, so the
//   rise is d at the crest on the midline and zero where the torso meets the couch.
//
// Camera: centre at (0, 0, camera_height_mm), looking down (-Z). Camera axes as in
// core/camera/camera_model.hpp (x right, y down, z forward). Untilted, camera x = world -Y and
// camera y = world -X, so image rows (v) run along the body with the HEAD AT THE TOP
// (v = 0 looks towards +X) and columns (u) run across (u = 0 looks towards +Y). The mount
// is tilted by camera_tilt_deg about the camera x axis; positive tilt turns the optical
// axis towards the head (+X). camera_to_world() gives the exact pose.
//
// Depth: radial distance along the pixel's (distorted) ray / depth_unit_mm, u16, 0 = invalid.
// The rays are core/RayTable's for intrinsics(), so ray(u, v) * depth * depth_unit_mm
// reproduces the scene in camera coordinates.
// Amplitude: albedo * cos(incidence) / distance^2, about 3000 on the couch under the camera;
// depth noise sigma = noise_mm_at_ref * (couch amplitude under the camera) / amplitude;
// pixels below 5 % of that reference amplitude are invalid (grazing flanks, far floor).
// Gaussian noise (inverse-CDF table, |z| <= 4.17) on depth and amplitude (sigma sqrt(a)).
// Edge pixels (a 4-neighbour more than 40 mm deeper or nearer) become flying pixels with
// probability flying_pixel_share: depth and amplitude a random mix of the two sides.
// A random dropout_share of pixels is invalid.
//
// Ground truth in Frame::truth, channels (truth_channels()):
//   0 thorax.displacement_mm   rise of the thorax crest above full exhale (>= 0)
//   1 abdomen.displacement_mm  rise of the abdomen crest above full exhale (>= 0)
//   2 thorax.volume_ml         torso volume above the couch top, X in [30, 330], all Y
//   3 abdomen.volume_ml        torso volume above the couch top, X in [-270, 30], all Y
//   4 phase                    thorax breathing phase in [0, 1), 0 = end of inhale (4-D CT)
// Breathing follows Lujan's model, rise = A * cos^4(pi * phase), with per-cycle random
// period and amplitude (cycle_variation); the abdomen follows the same cycles delayed by
// abdomen_lag_s. With a waveform (PhantomConfig::waveform, drivers/sim/breathing_waveform.hpp)
// the phantom plays it instead, at session time: thorax rise = thorax_amplitude_mm * w(t),
// abdomen rise = abdomen_amplitude_mm * w(t - abdomen_lag_s); rate_bpm and cycle_variation
// are then unused and the phase channel is NaN (a waveform has no known phase). Events
// (cough, breathing switch, couch shift) still apply on top. Session time of frame seq is seq / frame_rate_hz, so paced
// and unpaced runs give the same frames; frame seq is a pure function of (config, seq).
//
// Raw samples, intensity bias, board (what the ToF decode and the distance calibration are tested on):
// - raw_phase: each pixel's correlation samples c_k = B + A cos(phi + k pi/2) (u16, clipped at
//   65535 = saturated), phi = 2 pi d / range, A its amplitude, B = 400 (ambient) + A, with
//   Gaussian noise of one fixed sigma on every sample, chosen so that the decoded depth noise
//   equals the non-raw model's (noise_mm_at_ref * reference amplitude / A: it still falls with
//   amplitude); the decoded amplitude noise is that sigma / sqrt(2) (~15 at the defaults).
//   Flying pixels mix the two sides' samples; dropouts are saturated pixels. The Frame is
//   core::decode()'s (pixels below 5 % of the reference amplitude invalid by measured
//   amplitude); garbage frames are random samples, decoded.
// - intensity_bias_mm = s > 0 adds to every radial distance d (patient and board scene)
//     s (0.1 + 0.9 exp(-A / 1500)) + 0.1 s sin(8 pi d / 7494.8 mm) + pattern(u, v),
//   pattern = s (0.1 (2 r^2 - 1) + 0.05 x + 0.05 z(u, v)), r and x the pixel's normalised
//   distance from the image centre and column offset, z a fixed standard normal per pixel
//   (the same for every seed: a property of the camera). At s = 30: ~25 mm at amplitude 300,
//   ~6.6 mm at 3000, ~3 mm at 9000, pattern about +-3 mm smooth plus 1.5 mm per pixel.
// - scene "board": only a plane perpendicular to the optical axis at z = board_distance_mm
//   (camera coordinates, filling the view; no couch, floor or patient), vertical stripes
//   (constant along image columns) of PhantomScene::board_albedo, stripe k = floor(x /
//   board_stripe_width_mm + board_shift_stripes) mod 8 at camera x (core/tof's
//   StripedBoard, striped_board_levels: what a calibration from recorded board sessions
//   assumes). Amplitude as above with cos(incidence) = ray z. No truth channels.
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/camera/raw_phase_frame.hpp"
#include "drivers/frame_source.hpp"
#include "drivers/sim/breathing_waveform.hpp"

namespace respgate {

struct PhantomConfig {
  // camera
  int width = 200, height = 200;
  double hfov_deg = 40.0;
  double k1 = -0.05, k2 = 0.01, p1 = 0.0005, p2 = -0.0003;  // mild lens distortion (OpenCV model)
  double camera_height_mm = 1300.0;                         // camera centre above the couch top
  double camera_tilt_deg = 2.0;  // mount tilt about the camera x axis (+: axis towards the head)
  double frame_rate_hz = 20.0;
  float depth_unit_mm = 0.25f;
  bool realtime_pacing = true;  // false: read() returns immediately (tests, fast replay)
  // breathing
  double rate_bpm = 15.0;
  double thorax_amplitude_mm = 4.0;   // peak-to-peak rise of the thorax surface at its crest
  double abdomen_amplitude_mm = 8.0;  // same for the abdomen
  double abdomen_lag_s = 0.2;         // abdomen lags the chest by this much (negative: leads)
  double cycle_variation = 0.05;      // relative random variation of period/amplitude per cycle
  // Optional: play this waveform instead of the built-in cycles (see the top of this file).
  // Shared and immutable so that copies of a configuration stay cheap.
  std::shared_ptr<const BreathingWaveform> waveform;
  // noise
  double noise_mm_at_ref = 6.0;     // depth noise sigma at the couch amplitude under the camera
  double flying_pixel_share = 0.3;  // share of depth-edge pixels that become "flying" (mixed depth)
  double dropout_share = 0.002;     // random invalid pixels
  std::uint64_t seed = 1;
  // faults (seconds of session time since the first frame; negative = never)
  double stop_after_s = -1.0;     // read() stops delivering frames: kTimeout after the timeout
  double garbage_after_s = -1.0;  // frames become garbage (random depth and amplitude)
  double hang_after_s = -1.0;     // read() blocks once for hang_duration_s, ignoring its timeout
  double hang_duration_s = 2.0;   //   (a driver stuck inside a USB call: the watchdog's case)
  // Test and commissioning aid, controlled from outside the process: while this file exists
  // the camera is unplugged (see read() and reopen()); "" = never. Any process that may create
  // the file can take the simulated camera away: a fault-test and commissioning tool only.
  std::string unplug_file;
  // events in the patient's breathing and the room (session time; negative = never)
  double cough_at_s = -1.0;  // a cough: both halves jump up by cough_mm and back
  double cough_mm = 12.0;
  double cough_duration_s = 0.5;
  double switch_breathing_after_s = -1.0;  // chest and abdominal amplitudes swap (breathing type changes)
  double couch_shift_after_s = -1.0;       // the couch, with the patient, goes down by couch_shift_mm
  double couch_shift_mm = 10.0;            //   (depth path only; every depth grows by shift / cos of the ray)
  // ToF raw samples and distance errors (see "Raw samples, intensity bias, board" above)
  bool raw_phase = false;                // render c0..c3 and decode them with core/tof/tof_decode
  double modulation_hz = 20e6;           // with raw_phase: unambiguous range c / (2 f) = 7.49 m at 20 MHz
  double intensity_bias_mm = 0.0;        // scale of the systematic intensity-related distance error; 0 = none
  std::string scene = "patient";         // "patient" (couch, floor, breathing torso) or "board"
  double board_distance_mm = 1200.0;     // board plane, perpendicular to the optical axis, at z = this
  double board_stripe_width_mm = 100.0;  // width of one grey-level stripe (camera x)
  double board_shift_stripes = 0.0;      // the stripe pattern moved by this many stripe widths along +x

  bool operator==(const PhantomConfig&) const = default;
};

// Fixed scene dimensions (mm, couch coordinates), for tests and demos.
struct PhantomScene {
  static constexpr double floor_z_mm = -1100.0;
  static constexpr double couch_half_width_mm = 265.0;
  static constexpr double couch_head_end_x_mm = 900.0;
  static constexpr double couch_foot_end_x_mm = -1600.0;
  static constexpr double torso_top_x_mm = 330.0;      // shoulders
  static constexpr double torso_bottom_x_mm = -270.0;  // pelvis
  static constexpr double torso_mid_x_mm = 30.0;       // thorax / abdomen border
  static constexpr double torso_half_width_mm = 180.0;
  static constexpr double thorax_crest_x_mm = 180.0;
  static constexpr double abdomen_crest_x_mm = -120.0;
  // The board scene's 8 grey levels (albedo), darkest first; stripe k is level k mod 8.
  static constexpr std::array<double, 8> board_albedo{0.08, 0.14, 0.22, 0.32, 0.44, 0.58, 0.74, 0.92};
};

class SimPhantom final : public FrameSource {
 public:
  // Throws std::invalid_argument for an unusable configuration.
  explicit SimPhantom(const PhantomConfig& cfg);
  ~SimPhantom() override;
  SimPhantom(const SimPhantom&) = delete;
  SimPhantom& operator=(const SimPhantom&) = delete;

  [[nodiscard]] const CameraIntrinsics& intrinsics() const override;
  [[nodiscard]] double frame_rate_hz() const override;
  [[nodiscard]] float depth_unit_mm() const override;
  [[nodiscard]] const std::vector<std::string>& truth_channels() const override;
  [[nodiscard]] std::string describe() const override;
  // Renders the next frame into out without allocating and, with realtime_pacing, blocks
  // until it is due: the frame is rendered ahead of its slot, in the second half of the period
  // before it (not while the frame before is being processed), and handed over at it, so that
  // capture_ns to the frame's use is the consumer's time alone, as with a camera, whose frame
  // is complete when its exposure ends. kFault if out is not sized to intrinsics(); kTimeout if the next
  // frame is not due within the timeout (no frame is lost), or for ever after a stop fault.
  // Pacing: the first frame comes at once, then an absolute schedule next += period (no
  // drift); behind by more than 1 s (a stall), the schedule restarts instead of bursting.
  // capture_ns is CLOCK_MONOTONIC of the frame's slot in the schedule (a frame delivered late
  // keeps it), or of the render without pacing; seq counts 1, 2, 3, ...
  // Unplugged (unplug_file exists; a watcher thread looks every 20 ms): kFault at once, and
  // for every read after it until a reopen() succeeds, as an unplugged USB camera's handle
  // fails (LIBUSB_ERROR_NO_DEVICE) even after the cable is back.
  ReadStatus read(Frame& out, std::chrono::nanoseconds timeout) override;
  // Fails while unplug_file exists; otherwise the stream starts again: the next read delivers
  // the next frame at once and the schedule restarts from it (seq and session time go on
  // where they stopped). A stop fault (stop_after_s, kStop) is not undone: that camera stays
  // silent, reopened or not.
  bool reopen() override;

  // Runtime fault injection, callable from any thread. kStop is permanent (the camera is
  // gone); kGarbage lasts until inject_fault(kNone).
  enum class Fault { kNone, kStop, kGarbage };
  void inject_fault(Fault f);

  // Camera pose: camera coordinates (mm) -> couch coordinates (mm).
  [[nodiscard]] const Eigen::Isometry3d& camera_to_world() const;
  [[nodiscard]] const PhantomConfig& config() const;

  // With raw_phase: the raw samples of the newest frame read() returned (valid until the next
  // read()); nullptr when raw_phase is off.
  [[nodiscard]] const RawPhaseFrame* last_raw_phase() const;
  // Board scene: the grey level (0..7) each pixel sees; empty for the patient scene.
  [[nodiscard]] std::vector<std::int8_t> board_levels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace respgate
