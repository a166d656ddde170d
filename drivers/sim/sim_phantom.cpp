#include "drivers/sim/sim_phantom.hpp"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include "core/camera/ray_table.hpp"
#include "core/tof/distance_calibration.hpp"
#include "core/tof/tof_decode.hpp"
#include "drivers/clock.hpp"
#include "drivers/sim/breathing_model.hpp"
#include "drivers/sim/phantom_amplitude.hpp"
#include "drivers/sim/phantom_body.hpp"
#include "drivers/sim/sim_random.hpp"

namespace respgate {
namespace {

using Scene = PhantomScene;

// Reflectivity and the scale of the amplitude (drivers/sim/phantom_amplitude.hpp):
// amplitude = scale * albedo * cos / (d/1 m)^2, which puts the couch under a camera at 1.3 m
// near 3000.
using sim::kAlbedoCouch;
using sim::kAmplitudeNoisePerSqrt;
using sim::kAmplitudeScale;
using sim::kMinValidAmplitudeShare;
constexpr double kAlbedoBody = 0.7;
constexpr double kAlbedoFloor = 0.35;

constexpr double kFlyingEdgeStep_mm = 40.0;  // a depth step this large between neighbours is an edge
constexpr double kBodyLayerMargin_mm = 5.0;
constexpr double kStaticMarchStep_mm = 2.0;  // along the ray, at construction
constexpr double kFrameMarchStep_mm = 2.0;   // along the ray, per frame, inside the bracket
constexpr double kRootTolerance_mm = 1e-3;
constexpr std::int64_t kResyncAfter_ns = 1'000'000'000;  // behind by more: restart the schedule

// Raw samples and the intensity bias (the model is in the header).
constexpr double kAmbientOffset = 400.0;                       // correlation offset B = this + A
constexpr double kBiasAmplitudeScale = 1500.0;                 // the bias falls as exp(-A / this)
constexpr double kBiasWiggleRange_mm = 7494.8;                 // c / (2 * 20 MHz): the wiggle has period range / 4
constexpr std::uint64_t kPatternSeed = 0x7f4a7c15a5a5a5a5ULL;  // the camera's fixed pattern

enum class Surface { kBody, kCouch, kFloor };

struct Hit {
  double t_mm;
  Surface surface;
};

// Noiseless rendering of one pixel, with what the noise pass needs precomputed.
struct PixelState {
  float t_mm;            // radial distance
  float amp;             // amplitude
  float depth_sigma_mm;  // depth noise; negative: amplitude too low, the pixel is invalid
  float amp_sigma;       // amplitude noise
};

// A pixel whose ray may meet the breathing torso: its hit lies in [t_lo_mm, t_hi_mm] for
// every breathing state (t_lo: the most inhaled surface, t_hi: full exhale).
struct DynamicPixel {
  std::uint32_t index;
  float dir_x, dir_y, dir_z;
  float t_lo_mm, t_hi_mm;
};

std::int64_t clamp_timeout_ns(std::chrono::nanoseconds timeout) {
  // A day is "for ever" here and keeps the deadline arithmetic far from overflow.
  constexpr std::int64_t kMax_ns = 86'400LL * 1'000'000'000;
  return std::clamp<std::int64_t>(timeout.count(), 0, kMax_ns);
}

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("PhantomConfig: ") + what);
}

void validate(const PhantomConfig& c) {
  require(c.width >= 8 && c.width <= 4096 && c.height >= 8 && c.height <= 4096, "image size out of range");
  require(c.hfov_deg > 5.0 && c.hfov_deg < 120.0, "hfov_deg out of range");
  require(c.camera_height_mm >= 500.0 && c.camera_height_mm <= 5000.0, "camera_height_mm out of range");
  require(std::abs(c.camera_tilt_deg) <= 20.0, "camera_tilt_deg out of range");
  require(c.frame_rate_hz > 0.0 && c.frame_rate_hz <= 1000.0, "frame_rate_hz out of range");
  require(c.depth_unit_mm > 0.0f && c.depth_unit_mm <= 10.0f, "depth_unit_mm out of range");
  require(c.rate_bpm >= 1.0 && c.rate_bpm <= 60.0, "rate_bpm out of range");
  require(c.thorax_amplitude_mm >= 0.0 && c.thorax_amplitude_mm <= 50.0, "thorax_amplitude_mm out of range");
  require(c.abdomen_amplitude_mm >= 0.0 && c.abdomen_amplitude_mm <= 50.0, "abdomen_amplitude_mm out of range");
  require(std::abs(c.abdomen_lag_s) <= 2.0, "abdomen_lag_s out of range");
  require(c.cycle_variation >= 0.0 && c.cycle_variation <= 0.3, "cycle_variation out of range");
  if (c.waveform) {
    const std::string problem = c.waveform->problem();
    require(problem.empty(), problem.c_str());
    const double peak = c.waveform->max_rise() * std::max(c.thorax_amplitude_mm, c.abdomen_amplitude_mm);
    require(peak <= 150.0, "waveform: rise times amplitude exceeds 150 mm");
  }
  require(c.noise_mm_at_ref >= 0.0 && c.noise_mm_at_ref <= 100.0, "noise_mm_at_ref out of range");
  require(c.flying_pixel_share >= 0.0 && c.flying_pixel_share <= 1.0, "flying_pixel_share out of range");
  require(c.dropout_share >= 0.0 && c.dropout_share < 1.0, "dropout_share out of range");
  require(c.hang_duration_s >= 0.0 && c.hang_duration_s <= 60.0, "hang_duration_s out of range");
  require(c.cough_mm >= 0.0 && c.cough_mm <= 50.0, "cough_mm out of range");
  require(c.cough_duration_s >= 0.05 && c.cough_duration_s <= 5.0, "cough_duration_s out of range");
  require(std::abs(c.couch_shift_mm) <= 100.0, "couch_shift_mm out of range");
  require(c.modulation_hz >= 1e6 && c.modulation_hz <= 200e6, "modulation_hz out of range");
  require(c.intensity_bias_mm >= 0.0 && c.intensity_bias_mm <= 200.0, "intensity_bias_mm out of range");
  require(c.scene == "patient" || c.scene == "board", "scene must be \"patient\" or \"board\"");
  require(c.board_distance_mm >= 300.0 && c.board_distance_mm <= 5000.0, "board_distance_mm out of range");
  require(c.board_stripe_width_mm >= 5.0 && c.board_stripe_width_mm <= 2000.0, "board_stripe_width_mm out of range");
  require(std::abs(c.board_shift_stripes) <= 1000.0, "board_shift_stripes out of range");
}

// The highest the surface can rise: breathing (either amplitude once the breathing type may
// switch) plus a cough. The renderer brackets every moving pixel between exhale and this.
double max_rise_mm(const PhantomConfig& c, double amplitude_mm) {
  const double a =
      c.switch_breathing_after_s >= 0.0 ? std::max(c.thorax_amplitude_mm, c.abdomen_amplitude_mm) : amplitude_mm;
  const double breathing_max = c.waveform ? c.waveform->max_rise() : sim::BreathingCycles::max_rise(c.cycle_variation);
  return a * breathing_max + (c.cough_at_s >= 0.0 ? c.cough_mm : 0.0);
}

PhantomConfig validated(const PhantomConfig& c) {
  validate(c);
  return c;
}

CameraIntrinsics make_intrinsics(const PhantomConfig& c) {
  CameraIntrinsics in = CameraIntrinsics::with_fov(c.width, c.height, c.hfov_deg);
  in.k1 = c.k1;
  in.k2 = c.k2;
  in.p1 = c.p1;
  in.p2 = c.p2;
  return in;
}

Eigen::Isometry3d make_pose(const PhantomConfig& c) {
  // Columns: where the camera's x, y, z axes point in the couch frame (untilted).
  Eigen::Matrix3d looking_down;
  looking_down << 0.0, -1.0, 0.0,  //
      -1.0, 0.0, 0.0,              //
      0.0, 0.0, -1.0;
  const double tilt_rad = c.camera_tilt_deg * std::numbers::pi / 180.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = looking_down * Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.0, 0.0, c.camera_height_mm);
  return pose;
}

bool on_couch(double x_mm, double y_mm) {
  return std::abs(y_mm) <= Scene::couch_half_width_mm && x_mm <= Scene::couch_head_end_x_mm &&
         x_mm >= Scene::couch_foot_end_x_mm;
}

// Regula falsi (Illinois variant) for f(a) > 0 >= f(b): a root of a continuous f.
template <typename F>
double refine_root(const F& f, double a, double fa, double b, double fb) {
  int stale_side = 0;
  double c = b;
  for (int i = 0; i < 60 && b - a > kRootTolerance_mm; ++i) {
    c = (a * fb - b * fa) / (fb - fa);
    const double fc = f(c);
    if (fc > 0.0) {
      a = c;
      fa = fc;
      if (stale_side == 1) fb *= 0.5;
      stale_side = 1;
    } else {
      b = c;
      fb = fc;
      if (stale_side == -1) fa *= 0.5;
      stale_side = -1;
      if (fc == 0.0) break;
    }
    if (std::abs(fc) < 0.1 * kRootTolerance_mm) break;
  }
  return c;
}

// The first t in [t0, t1] where f(t) <= 0, marching in steps then refining the first
// bracket. Features thinner than the step along the ray may be missed (grazing slivers).
template <typename F>
std::optional<double> first_root(const F& f, double t0, double t1, double step_mm) {
  double a = t0;
  double fa = f(a);
  if (fa <= 0.0) return a;
  while (a < t1) {
    const double b = std::min(a + step_mm, t1);
    const double fb = f(b);
    if (fb <= 0.0) return refine_root(f, a, fa, b, fb);
    a = b;
    fa = fb;
  }
  return std::nullopt;
}

std::uint16_t quantise(double value, double scale) {
  const double q = value * scale + 0.5;
  if (!(q > 0.0)) return 0;
  if (q >= 65535.0) return 65535;
  return static_cast<std::uint16_t>(q);  // truncation of a positive value: rounding
}

}  // namespace

struct SimPhantom::Impl {
  explicit Impl(const PhantomConfig& c);
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // Construction.
  void build_static_scene();
  [[nodiscard]] Hit cast_ray(const Eigen::Vector3d& dir, double step_mm) const;
  [[nodiscard]] double body_gap_mm(const Eigen::Vector3d& dir, double t_mm) const;
  [[nodiscard]] double amplitude_at(const Eigen::Vector3d& dir, const Hit& hit) const;
  [[nodiscard]] PixelState pixel_state(double t_mm, double amp) const;

  // Per frame.
  [[nodiscard]] bool stopped_before(std::uint64_t seq);
  [[nodiscard]] bool garbage_at(std::uint64_t seq) const;
  void render_scene(std::uint64_t seq, Frame& out);
  void render_dynamic_pixels();
  void render_camera_effects(Frame& out);
  void render_garbage(Frame& out);
  // Board scene, raw samples, intensity bias (for the ToF decode and the distance calibration).
  void build_board_scene(const RayTable& rays);
  void setup_raw_and_bias();
  void render_raw_camera_effects(Frame& out);
  void render_raw_garbage(Frame& out);
  [[nodiscard]] float bias_mm(std::size_t i, float amp, float t_mm) const {
    const double s = cfg.intensity_bias_mm;
    return static_cast<float>(s * (0.1 + 0.9 * std::exp(-static_cast<double>(amp) / kBiasAmplitudeScale)) +
                              0.1 * s *
                                  std::sin(8.0 * std::numbers::pi * static_cast<double>(t_mm) / kBiasWiggleRange_mm)) +
           bias_pattern_mm[i];
  }
  [[nodiscard]] std::uint32_t flying_partner(int u, int v) const;
  // The built-in cycles, or the configured waveform (phase unknown: NaN).
  [[nodiscard]] sim::BreathingSample breathing_at(sim::BreathingCycles& cycles, double t_s) const {
    if (!cfg.waveform) return cycles.sample(t_s);
    return {cfg.waveform->at(t_s), std::numeric_limits<double>::quiet_NaN()};
  }
  [[nodiscard]] double session_since_first_s(std::uint64_t seq) const {
    return static_cast<double>(seq - 1) / cfg.frame_rate_hz;
  }

  PhantomConfig cfg;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d pose;
  std::vector<std::string> channels{"thorax.displacement_mm", "abdomen.displacement_mm", "thorax.volume_ml",
                                    "abdomen.volume_ml", "phase"};
  sim::PhantomBody body;
  sim::BreathingCycles thorax_cycles;
  sim::BreathingCycles abdomen_cycles;
  double max_thorax_mm;
  double max_abdomen_mm;
  double body_top_z_mm;

  std::vector<PixelState> clean;  // noiseless image (static pixels never change)
  std::vector<DynamicPixel> dynamic;

  double reference_amplitude;  // couch under the camera
  double min_valid_amplitude;
  double sigma_scale;  // depth sigma * amplitude
  double depth_scale;  // 1 / depth_unit_mm
  double log_keep;     // log(1 - dropout_share), for geometric gaps between dropouts

  const sim::NormalTable& gauss = sim::NormalTable::instance();  // built here, not in read()
  std::mt19937_64 rng;
  std::uint64_t last_seq = 0;
  std::int64_t period_ns;
  std::int64_t next_due_ns = 0;
  bool stopped = false;
  std::atomic<int> injected{static_cast<int>(Fault::kNone)};
  bool hung = false;  // the hang fault has happened
  // The unplug aid: the watcher mirrors whether cfg.unplug_file exists (so that read() makes
  // no system call for it); closed: unplugged since the last successful reopen.
  std::atomic<bool> unplugged{false};
  std::atomic<bool> stop_watcher{false};
  std::thread watcher;
  bool closed = false;
  void watch_unplug_file();
  std::vector<double> down_share;  // per pixel: cosine between its ray and straight down
  double couch_shift_now_mm = 0.0;
  // A cough: up to cough_mm in the first fifth of cough_duration_s (abrupt, as a cough is),
  // back down over the rest.
  [[nodiscard]] double cough_mm_at(double t_s) const {
    if (cfg.cough_at_s < 0.0 || t_s < cfg.cough_at_s || t_s > cfg.cough_at_s + cfg.cough_duration_s) return 0.0;
    const double x = (t_s - cfg.cough_at_s) / cfg.cough_duration_s;
    return cfg.cough_mm * (x < 0.2 ? x / 0.2 : (1.0 - x) / 0.8);
  }

  // Board scene, raw samples, intensity bias.
  bool board = false;                    // scene "board"
  std::vector<std::int8_t> board_level;  // per pixel, board scene only
  bool bias_on = false;
  std::vector<float> bias_pattern_mm;  // fixed per-pixel part of the intensity bias
  RawPhaseFrame raw;                   // sized only with raw_phase
  TofDecodeParams decode_params;
  double sample_sigma = 0.0;  // noise of one correlation sample
};

SimPhantom::Impl::Impl(const PhantomConfig& c)
    : cfg(validated(c)),
      intrinsics(make_intrinsics(c)),
      pose(make_pose(c)),
      thorax_cycles(c.rate_bpm, c.cycle_variation, c.seed, -(std::abs(c.abdomen_lag_s) + 1.0)),
      abdomen_cycles(c.rate_bpm, c.cycle_variation, c.seed, -(std::abs(c.abdomen_lag_s) + 1.0)),
      max_thorax_mm(max_rise_mm(c, c.thorax_amplitude_mm)),
      max_abdomen_mm(max_rise_mm(c, c.abdomen_amplitude_mm)),
      body_top_z_mm(sim::PhantomBody::max_height_mm(max_thorax_mm, max_abdomen_mm) + kBodyLayerMargin_mm),
      reference_amplitude(kAmplitudeScale * kAlbedoCouch / std::pow(c.camera_height_mm / 1000.0, 2)),
      min_valid_amplitude(kMinValidAmplitudeShare * reference_amplitude),
      sigma_scale(c.noise_mm_at_ref * reference_amplitude),
      depth_scale(1.0 / static_cast<double>(c.depth_unit_mm)),
      log_keep(std::log1p(-c.dropout_share)),
      period_ns(static_cast<std::int64_t>(std::llround(1e9 / c.frame_rate_hz))) {
  setup_raw_and_bias();
  build_static_scene();
  if (!cfg.unplug_file.empty()) {
    unplugged.store(access(cfg.unplug_file.c_str(), F_OK) == 0);
    watcher = std::thread([this] { watch_unplug_file(); });
  }
}

SimPhantom::Impl::~Impl() {
  stop_watcher.store(true);
  if (watcher.joinable()) watcher.join();
}

// Off the acquisition thread: the file is looked at here, every 20 ms, and read() only
// loads the flag.
void SimPhantom::Impl::watch_unplug_file() {
  constexpr std::int64_t kPoll_ns = 20'000'000;
  while (!stop_watcher.load()) {
    unplugged.store(access(cfg.unplug_file.c_str(), F_OK) == 0);
    sleep_until_ns(monotonic_ns() + kPoll_ns);
  }
}

// f(t) = height of the ray point above the body surface; <= 0 once the ray is inside.
double SimPhantom::Impl::body_gap_mm(const Eigen::Vector3d& dir, double t_mm) const {
  const Eigen::Vector3d p = pose.translation() + t_mm * dir;
  return p.z() - body.height_mm(p.x(), p.y());
}

// First surface along the ray for the body's current breathing state. The body lives in the
// layer 0 <= Z <= body_top_z_mm above the couch; below it the couch top or the floor is
// met analytically (a ray from the centre leaving the couch never passes under it).
Hit SimPhantom::Impl::cast_ray(const Eigen::Vector3d& dir, double step_mm) const {
  const double cam_z = pose.translation().z();
  const double t_top = (cam_z - body_top_z_mm) / -dir.z();
  const double t_couch = cam_z / -dir.z();
  const Eigen::Vector3d at_top = pose.translation() + t_top * dir;
  const Eigen::Vector3d at_couch = pose.translation() + t_couch * dir;
  const double w = sim::PhantomBody::max_half_width_mm();
  const bool misses_body = (at_top.y() > w && at_couch.y() > w) || (at_top.y() < -w && at_couch.y() < -w);
  if (!misses_body) {
    const auto gap = [&](double t) { return body_gap_mm(dir, t); };
    // The gap also vanishes on the bare couch top (body height 0, Z = 0): a body hit must
    // lie above it.
    if (const auto t = first_root(gap, t_top, t_couch, step_mm); t && cam_z + *t * dir.z() > kRootTolerance_mm)
      return {*t, Surface::kBody};
  }
  if (on_couch(at_couch.x(), at_couch.y())) return {t_couch, Surface::kCouch};
  return {(cam_z - Scene::floor_z_mm) / -dir.z(), Surface::kFloor};
}

double SimPhantom::Impl::amplitude_at(const Eigen::Vector3d& dir, const Hit& hit) const {
  double cos_incidence = -dir.z();
  double albedo = hit.surface == Surface::kCouch ? kAlbedoCouch : kAlbedoFloor;
  if (hit.surface == Surface::kBody) {
    const Eigen::Vector3d p = pose.translation() + hit.t_mm * dir;
    const Eigen::Vector2d g = body.gradient(p.x(), p.y());
    const Eigen::Vector3d normal = Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
    cos_incidence = -normal.dot(dir);
    albedo = kAlbedoBody;
  }
  const double d_m = hit.t_mm / 1000.0;
  return kAmplitudeScale * albedo * std::max(cos_incidence, 0.0) / (d_m * d_m);
}

PixelState SimPhantom::Impl::pixel_state(double t_mm, double amp) const {
  const double depth_sigma_mm = amp >= min_valid_amplitude ? sigma_scale / amp : -1.0;
  return {static_cast<float>(t_mm), static_cast<float>(amp), static_cast<float>(depth_sigma_mm),
          static_cast<float>(kAmplitudeNoisePerSqrt * std::sqrt(amp))};
}

void SimPhantom::Impl::build_static_scene() {
  const RayTable rays(intrinsics);
  if (board) {
    build_board_scene(rays);
    return;
  }
  const std::size_t n = static_cast<std::size_t>(cfg.width) * static_cast<std::size_t>(cfg.height);
  std::vector<Eigen::Vector3d> dirs(n);
  for (std::size_t i = 0; i < n; ++i) {
    dirs[i] = pose.linear() * rays.ray(i).cast<double>();
    require(dirs[i].z() < -0.05, "camera sees the horizon (tilt or field of view too large)");
  }
  down_share.resize(n);
  for (std::size_t i = 0; i < n; ++i) down_share[i] = -dirs[i].z();
  std::vector<double> inhaled_t_mm(n);
  body.set_breathing(max_thorax_mm, max_abdomen_mm);
  for (std::size_t i = 0; i < n; ++i) inhaled_t_mm[i] = cast_ray(dirs[i], kStaticMarchStep_mm).t_mm;
  body.set_breathing(0.0, 0.0);
  clean.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Hit exhaled = cast_ray(dirs[i], kStaticMarchStep_mm);
    clean[i] = pixel_state(exhaled.t_mm, amplitude_at(dirs[i], exhaled));
    // Breathing only raises the surface, so every state's hit lies between the two.
    if (inhaled_t_mm[i] < exhaled.t_mm - kRootTolerance_mm) {
      const Eigen::Vector3f d = dirs[i].cast<float>();
      dynamic.push_back({static_cast<std::uint32_t>(i), d.x(), d.y(), d.z(), static_cast<float>(inhaled_t_mm[i]),
                         static_cast<float>(exhaled.t_mm)});
    }
  }
}

void SimPhantom::Impl::render_dynamic_pixels() {
  for (const DynamicPixel& px : dynamic) {
    const Eigen::Vector3d dir(px.dir_x, px.dir_y, px.dir_z);
    const auto gap = [&](double t) { return body_gap_mm(dir, t); };
    // By the bracket property a root exists; rounding can only move it to an end.
    const double t = first_root(gap, px.t_lo_mm, px.t_hi_mm, kFrameMarchStep_mm).value_or(px.t_hi_mm);
    const Eigen::Vector3d p = pose.translation() + t * dir;
    const Hit hit{t, p.z() > kRootTolerance_mm ? Surface::kBody : Surface::kCouch};
    clean[px.index] = pixel_state(t, amplitude_at(dir, hit));
  }
}

// The 4-neighbour across the largest depth step, if the step makes this an edge pixel;
// otherwise the pixel itself.
std::uint32_t SimPhantom::Impl::flying_partner(int u, int v) const {
  const std::size_t w = static_cast<std::size_t>(cfg.width);
  const std::size_t i = static_cast<std::size_t>(v) * w + static_cast<std::size_t>(u);
  const float t = clean[i].t_mm;
  std::size_t best = i;
  float best_step = static_cast<float>(kFlyingEdgeStep_mm);
  const auto consider = [&](std::size_t j) {
    const float step = std::abs(clean[j].t_mm - t);
    if (step > best_step) {
      best_step = step;
      best = j;
    }
  };
  if (u > 0) consider(i - 1);
  if (u + 1 < cfg.width) consider(i + 1);
  if (v > 0) consider(i - w);
  if (v + 1 < cfg.height) consider(i + w);
  return static_cast<std::uint32_t>(best);
}

// Flying pixels, amplitude-dependent noise, low-amplitude invalidation, dropouts.
void SimPhantom::Impl::render_camera_effects(Frame& out) {
  const std::size_t n = clean.size();
  const auto next_gap = [&]() -> std::size_t {
    if (cfg.dropout_share <= 0.0) return n;
    const double u = 1.0 - sim::uniform01(rng());  // (0, 1]
    return static_cast<std::size_t>(std::min(std::floor(std::log(u) / log_keep), static_cast<double>(n)));
  };
  std::size_t next_dropout = next_gap();
  std::size_t i = 0;
  for (int v = 0; v < cfg.height; ++v) {
    for (int u = 0; u < cfg.width; ++u, ++i) {
      // One draw per pixel: bits 0-15 depth noise, 16-31 amplitude noise, 32-47 "is it
      // flying", 48-63 the flying mixture.
      const std::uint64_t bits = rng();
      PixelState px = clean[i];
      if (cfg.flying_pixel_share > 0.0) {
        const std::uint32_t j = flying_partner(u, v);
        if (j != i && static_cast<double>((bits >> 32) & 0xffffU) * 0x1p-16 < cfg.flying_pixel_share) {
          // The pixel sees both sides of the edge: a random mixture of the two.
          const double mix = (static_cast<double>(bits >> 48) + 0.5) * 0x1p-16;
          px = pixel_state(px.t_mm + mix * (clean[j].t_mm - px.t_mm), px.amp + mix * (clean[j].amp - px.amp));
        }
      }
      if (bias_on) px.t_mm += bias_mm(i, px.amp, px.t_mm);
      if (couch_shift_now_mm != 0.0) px.t_mm += static_cast<float>(couch_shift_now_mm / down_share[i]);
      out.amplitude[i] = quantise(px.amp + px.amp_sigma * gauss(bits >> 16), 1.0);
      bool valid = px.depth_sigma_mm >= 0.0f;
      if (i == next_dropout) {
        valid = false;
        next_dropout = i + 1 + next_gap();
      }
      const std::uint16_t q = quantise(px.t_mm + px.depth_sigma_mm * gauss(bits), depth_scale);
      // 0 is reserved for invalid; 65535 means beyond the range: invalid too.
      out.depth[i] = !valid || q == 65535 ? std::uint16_t{0} : std::max<std::uint16_t>(q, 1);
    }
  }
}

void SimPhantom::Impl::render_garbage(Frame& out) {
  for (std::size_t i = 0; i < out.depth.size(); ++i) {
    const std::uint64_t bits = rng();
    out.depth[i] = static_cast<std::uint16_t>(bits & 0xffffU);
    out.amplitude[i] = static_cast<std::uint16_t>((bits >> 16) & 0xffffU);
  }
}

bool SimPhantom::Impl::stopped_before(std::uint64_t seq) {
  if (injected.load(std::memory_order_relaxed) == static_cast<int>(Fault::kStop)) stopped = true;
  if (cfg.stop_after_s >= 0.0 && session_since_first_s(seq) >= cfg.stop_after_s) stopped = true;
  return stopped;
}

bool SimPhantom::Impl::garbage_at(std::uint64_t seq) const {
  if (injected.load(std::memory_order_relaxed) == static_cast<int>(Fault::kGarbage)) return true;
  return cfg.garbage_after_s >= 0.0 && session_since_first_s(seq) >= cfg.garbage_after_s;
}

void SimPhantom::Impl::render_scene(std::uint64_t seq, Frame& out) {
  const double t_s = static_cast<double>(seq) / cfg.frame_rate_hz;
  const sim::BreathingSample thorax = breathing_at(thorax_cycles, t_s);
  const sim::BreathingSample abdomen = breathing_at(abdomen_cycles, t_s - cfg.abdomen_lag_s);
  const bool switched = cfg.switch_breathing_after_s >= 0.0 && t_s >= cfg.switch_breathing_after_s;
  const double cough = cough_mm_at(t_s);
  const double thorax_mm = (switched ? cfg.abdomen_amplitude_mm : cfg.thorax_amplitude_mm) * thorax.rise + cough;
  const double abdomen_mm = (switched ? cfg.thorax_amplitude_mm : cfg.abdomen_amplitude_mm) * abdomen.rise + cough;
  couch_shift_now_mm = cfg.couch_shift_after_s >= 0.0 && t_s >= cfg.couch_shift_after_s ? cfg.couch_shift_mm : 0.0;

  // Each frame's noise depends on (seed, seq) only, not on the frames before it.
  rng.seed(sim::splitmix64(cfg.seed ^ sim::splitmix64(seq)));
  if (garbage_at(seq)) {
    // the camera is broken, the patient still breathes
    if (cfg.raw_phase)
      render_raw_garbage(out);
    else
      render_garbage(out);
  } else {
    body.set_breathing(thorax_mm, abdomen_mm);
    if (!board) render_dynamic_pixels();
    if (cfg.raw_phase)
      render_raw_camera_effects(out);
    else
      render_camera_effects(out);
  }
  if (board) {
    out.truth_count = 0;
    return;
  }
  out.truth[0] = static_cast<float>(thorax_mm);
  out.truth[1] = static_cast<float>(abdomen_mm);
  out.truth[2] = static_cast<float>(body.thorax_volume_ml(thorax_mm));
  out.truth[3] = static_cast<float>(body.abdomen_volume_ml(abdomen_mm));
  out.truth[4] = static_cast<float>(thorax.phase);
  out.truth_count = 5;
}

// ---- Board scene, raw samples, intensity bias -------------------------------------------------

void SimPhantom::Impl::setup_raw_and_bias() {
  board = cfg.scene == "board";
  if (board) channels.clear();  // no ground truth on a board
  const std::size_t n = static_cast<std::size_t>(cfg.width) * static_cast<std::size_t>(cfg.height);
  bias_on = cfg.intensity_bias_mm > 0.0;
  if (bias_on) {
    bias_pattern_mm.resize(n);
    const double cx = 0.5 * (cfg.width - 1), cy = 0.5 * (cfg.height - 1);
    const double s = cfg.intensity_bias_mm;
    std::size_t i = 0;
    for (int v = 0; v < cfg.height; ++v)
      for (int u = 0; u < cfg.width; ++u, ++i) {
        const double x = (u - cx) / cx, y = (v - cy) / cy;
        const double r2 = 0.5 * (x * x + y * y);  // 0 at the centre, 1 in the corners
        const double z = gauss(sim::splitmix64(kPatternSeed ^ i));
        bias_pattern_mm[i] = static_cast<float>(s * (0.1 * (2.0 * r2 - 1.0) + 0.05 * x + 0.05 * z));
      }
  }
  if (cfg.raw_phase) {
    raw.resize(cfg.width, cfg.height);
    raw.modulation_hz = cfg.modulation_hz;
    decode_params.saturation_level = 65535;
    decode_params.min_amplitude = min_valid_amplitude;
    decode_params.depth_unit_mm = cfg.depth_unit_mm;
    // Depth sigma = range / (2 pi) * sample_sigma / (sqrt(2) A) must equal sigma_scale / A.
    sample_sigma = sigma_scale * 2.0 * std::numbers::pi * std::numbers::sqrt2 / unambiguous_range_mm(cfg.modulation_hz);
  }
}

void SimPhantom::Impl::build_board_scene(const RayTable& rays) {
  const std::size_t n = static_cast<std::size_t>(cfg.width) * static_cast<std::size_t>(cfg.height);
  clean.resize(n);
  // The board a calibration from recorded sessions assumes is this one: one function for both.
  board_level =
      striped_board_levels(intrinsics, {cfg.board_distance_mm, cfg.board_stripe_width_mm, cfg.board_shift_stripes},
                           static_cast<int>(Scene::board_albedo.size()));
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d r = rays.ray(i).cast<double>();
    const double t = cfg.board_distance_mm / r.z();
    const int level = board_level[i];
    const double d_m = t / 1000.0;
    clean[i] =
        pixel_state(t, kAmplitudeScale * Scene::board_albedo[static_cast<std::size_t>(level)] * r.z() / (d_m * d_m));
  }
}

// As render_camera_effects, but in the correlation domain, decoded by core.
void SimPhantom::Impl::render_raw_camera_effects(Frame& out) {
  const std::size_t n = clean.size();
  const auto next_gap = [&]() -> std::size_t {
    if (cfg.dropout_share <= 0.0) return n;
    const double u = 1.0 - sim::uniform01(rng());  // (0, 1]
    return static_cast<std::size_t>(std::min(std::floor(std::log(u) / log_keep), static_cast<double>(n)));
  };
  const double phase_per_mm = 2.0 * std::numbers::pi / unambiguous_range_mm(cfg.modulation_hz);
  // Noiseless samples of clean pixel j (with the bias): I = c0 - B, Q = c3 - B.
  const auto phasor = [&](std::size_t j, double& i_part, double& q_part, double& amp) {
    const PixelState& p = clean[j];
    const double t = static_cast<double>(p.t_mm) + (bias_on ? static_cast<double>(bias_mm(j, p.amp, p.t_mm)) : 0.0);
    amp = p.amp;
    i_part = amp * std::cos(phase_per_mm * t);
    q_part = amp * std::sin(phase_per_mm * t);
  };
  std::size_t next_dropout = next_gap();
  std::size_t i = 0;
  for (int v = 0; v < cfg.height; ++v) {
    for (int u = 0; u < cfg.width; ++u, ++i) {
      // Draw 1: bits 32-47 "is it flying", 48-63 the mixture; draw 2: four sample noises.
      const std::uint64_t bits = rng();
      const std::uint64_t noise = rng();
      double ip = 0, qp = 0, amp = 0;
      phasor(i, ip, qp, amp);
      if (cfg.flying_pixel_share > 0.0) {
        const std::uint32_t j = flying_partner(u, v);
        if (j != i && static_cast<double>((bits >> 32) & 0xffffU) * 0x1p-16 < cfg.flying_pixel_share) {
          // The pixel integrates light from both sides of the edge: its samples mix.
          const double mix = (static_cast<double>(bits >> 48) + 0.5) * 0x1p-16;
          double ij = 0, qj = 0, aj = 0;
          phasor(j, ij, qj, aj);
          ip += mix * (ij - ip);
          qp += mix * (qj - qp);
          amp += mix * (aj - amp);
        }
      }
      const double b = kAmbientOffset + amp;
      if (i == next_dropout) {
        for (auto& plane : raw.samples) plane[i] = 65535;  // saturated: the decode drops it
        next_dropout = i + 1 + next_gap();
        continue;
      }
      const double sg = sample_sigma;
      raw.samples[0][i] = quantise(b + ip + sg * gauss(noise), 1.0);
      raw.samples[1][i] = quantise(b - qp + sg * gauss(noise >> 16), 1.0);
      raw.samples[2][i] = quantise(b - ip + sg * gauss(noise >> 32), 1.0);
      raw.samples[3][i] = quantise(b + qp + sg * gauss(noise >> 48), 1.0);
    }
  }
  decode(raw, decode_params, out);
}

void SimPhantom::Impl::render_raw_garbage(Frame& out) {
  for (std::size_t i = 0; i < raw.pixel_count(); ++i) {
    const std::uint64_t bits = rng();
    for (std::size_t k = 0; k < 4; ++k) raw.samples[k][i] = static_cast<std::uint16_t>((bits >> (16 * k)) & 0xffffU);
  }
  decode(raw, decode_params, out);
}

SimPhantom::SimPhantom(const PhantomConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
SimPhantom::~SimPhantom() = default;

const CameraIntrinsics& SimPhantom::intrinsics() const { return impl_->intrinsics; }
double SimPhantom::frame_rate_hz() const { return impl_->cfg.frame_rate_hz; }
float SimPhantom::depth_unit_mm() const { return impl_->cfg.depth_unit_mm; }
const std::vector<std::string>& SimPhantom::truth_channels() const { return impl_->channels; }
const Eigen::Isometry3d& SimPhantom::camera_to_world() const { return impl_->pose; }
const PhantomConfig& SimPhantom::config() const { return impl_->cfg; }
const RawPhaseFrame* SimPhantom::last_raw_phase() const { return impl_->cfg.raw_phase ? &impl_->raw : nullptr; }
std::vector<std::int8_t> SimPhantom::board_levels() const { return impl_->board_level; }

std::string SimPhantom::describe() const {
  const PhantomConfig& c = impl_->cfg;
  char text[256];
  std::snprintf(text, sizeof text,
                "sim phantom %dx%d @ %.1f Hz, %.1f bpm, thorax %.1f mm, abdomen %.1f mm, noise %.1f mm, seed %llu",
                c.width, c.height, c.frame_rate_hz, c.rate_bpm, c.thorax_amplitude_mm, c.abdomen_amplitude_mm,
                c.noise_mm_at_ref, static_cast<unsigned long long>(c.seed));
  std::string d = text;
  if (c.scene == "board") d += ", board scene at " + std::to_string(static_cast<int>(c.board_distance_mm)) + " mm";
  if (c.raw_phase) d += ", raw phase samples at " + std::to_string(c.modulation_hz / 1e6).substr(0, 5) + " MHz";
  if (c.intensity_bias_mm > 0.0) d += ", intensity bias " + std::to_string(c.intensity_bias_mm).substr(0, 5) + " mm";
  return d;
}

bool SimPhantom::reopen() {
  Impl& s = *impl_;
  if (!s.cfg.unplug_file.empty() && access(s.cfg.unplug_file.c_str(), F_OK) == 0) {
    s.unplugged.store(true);
    s.closed = true;
    return false;  // no such device
  }
  s.unplugged.store(false);
  s.closed = false;
  s.next_due_ns = 0;  // a new stream: its first frame at once
  return true;
}

void SimPhantom::inject_fault(Fault f) { impl_->injected.store(static_cast<int>(f), std::memory_order_relaxed); }

ReadStatus SimPhantom::read(Frame& out, std::chrono::nanoseconds timeout) {
  Impl& s = *impl_;
  const std::size_t n = s.clean.size();
  if (out.width != s.cfg.width || out.height != s.cfg.height || out.depth.size() != n || out.amplitude.size() != n)
    return ReadStatus::kFault;

  if (s.unplugged.load(std::memory_order_relaxed)) s.closed = true;
  if (s.closed) return ReadStatus::kFault;  // the device is gone: fails at once, until reopened
  const std::int64_t now_ns = monotonic_ns();
  const std::int64_t give_up_ns = now_ns + clamp_timeout_ns(timeout);
  const std::uint64_t seq = s.last_seq + 1;
  if (s.stopped_before(seq)) {
    sleep_until_ns(give_up_ns);
    return ReadStatus::kTimeout;
  }
  if (!s.hung && s.cfg.hang_after_s >= 0.0 && s.session_since_first_s(seq) >= s.cfg.hang_after_s) {
    s.hung = true;  // once: block past any timeout, as a stuck driver would
    sleep_until_ns(now_ns + static_cast<std::int64_t>(s.cfg.hang_duration_s * 1e9));
    return ReadStatus::kTimeout;
  }
  std::int64_t scheduled_ns = 0;
  if (s.cfg.realtime_pacing) {
    // Absolute schedule, next += period: no drift. After a long stall (debugger, suspended
    // VM) restart the schedule instead of delivering a burst of stale frames.
    if (s.next_due_ns == 0 || now_ns - s.next_due_ns > kResyncAfter_ns) s.next_due_ns = now_ns;
    if (s.next_due_ns > give_up_ns) {
      sleep_until_ns(give_up_ns);
      return ReadStatus::kTimeout;
    }
    scheduled_ns = s.next_due_ns;
    s.next_due_ns += s.period_ns;
  }
  s.last_seq = seq;
  out.seq = seq;
  // The exposure time, as a camera stamps it: the frame's slot in the schedule. A frame
  // delivered late (after a stall, in a burst) keeps its old capture time.
  out.capture_ns = s.cfg.realtime_pacing ? scheduled_ns : monotonic_ns();
  out.depth_unit_mm = s.cfg.depth_unit_mm;
  s.raw.seq = seq;
  s.raw.capture_ns = out.capture_ns;
  // Rendered ahead of its slot and handed over at it, as a camera hands over a frame complete
  // when its exposure ends: the time from capture_ns to the frame's use is the consumer's own,
  // not the rendering's. Rendered in the second half of the period before the slot, not at
  // once: a camera costs the host nothing while the frame before is processed, and a render
  // then would compete with that processing for the cores. The content depends on seq only,
  // not on when it is rendered.
  if (s.cfg.realtime_pacing) sleep_until_ns(scheduled_ns - s.period_ns / 2);
  s.render_scene(seq, out);
  if (s.cfg.realtime_pacing) sleep_until_ns(scheduled_ns);
  return ReadStatus::kFrame;
}

}  // namespace respgate
