// The simulated breathing phantom: determinism, pacing, ground truth, geometry, faults.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <numeric>
#include <thread>
#include <vector>

#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include "core/camera/ray_table.hpp"
#include "drivers/clock.hpp"
#include "drivers/sim/sim_phantom.hpp"

#include "tests/support/allocation_counter.hpp"
#include "tests/support/statistics.hpp"

namespace respgate {
namespace {

using namespace std::chrono_literals;

PhantomConfig fast_config() {
  PhantomConfig c;
  c.realtime_pacing = false;
  return c;
}

PhantomConfig noise_free_config() {
  PhantomConfig c = fast_config();
  c.noise_mm_at_ref = 0.0;
  c.flying_pixel_share = 0.0;
  c.dropout_share = 0.0;
  return c;
}

Frame make_frame(const FrameSource& src) {
  Frame f;
  f.resize(src.intrinsics().width, src.intrinsics().height);
  return f;
}

void read_ok(FrameSource& src, Frame& f) { REQUIRE(src.read(f, 1s) == ReadStatus::kFrame); }

// Pixel point in couch coordinates, reconstructed as the pipeline does: ray * depth.
Eigen::Vector3d world_point(const SimPhantom& src, const RayTable& rays, const Frame& f, std::size_t i) {
  const double d_mm = f.depth[i] * static_cast<double>(f.depth_unit_mm);
  return src.camera_to_world() * (rays.ray(i).cast<double>() * d_mm);
}

std::size_t pixel_looking_at(const SimPhantom& src, const Eigen::Vector3d& world_mm) {
  const Eigen::Vector2d px = src.intrinsics().project(src.camera_to_world().inverse() * world_mm);
  const int u = static_cast<int>(std::lround(px.x()));
  const int v = static_cast<int>(std::lround(px.y()));
  REQUIRE(u >= 0);
  REQUIRE(u < src.intrinsics().width);
  REQUIRE(v >= 0);
  REQUIRE(v < src.intrinsics().height);
  return static_cast<std::size_t>(v) * static_cast<std::size_t>(src.intrinsics().width) + static_cast<std::size_t>(u);
}

double rms_plane_residual_mm(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  return std::sqrt(eig.eigenvalues()(0) / static_cast<double>(pts.size()));  // smallest
}

}  // namespace

TEST_CASE("phantom reports its camera and channels", "[sim]") {
  PhantomConfig c = fast_config();
  const SimPhantom src(c);
  const CameraIntrinsics& in = src.intrinsics();
  CHECK(in.width == 200);
  CHECK(in.height == 200);
  CHECK(in.k1 == c.k1);
  CHECK(in.k2 == c.k2);
  CHECK(in.p1 == c.p1);
  CHECK(in.p2 == c.p2);
  CHECK(src.frame_rate_hz() == 20.0);
  CHECK(src.depth_unit_mm() == 0.25f);
  const std::vector<std::string> expected{"thorax.displacement_mm", "abdomen.displacement_mm", "thorax.volume_ml",
                                          "abdomen.volume_ml", "phase"};
  CHECK(src.truth_channels() == expected);
  CHECK_FALSE(src.describe().empty());

  c.frame_rate_hz = 0.0;
  CHECK_THROWS_AS(SimPhantom(c), std::invalid_argument);
}

TEST_CASE("same seed gives identical frames, another seed does not", "[sim]") {
  PhantomConfig c = fast_config();
  c.seed = 7;
  SimPhantom a(c), b(c);
  c.seed = 8;
  SimPhantom other(c);
  Frame fa = make_frame(a), fb = make_frame(b), fo = make_frame(other);
  for (std::uint64_t k = 1; k <= 5; ++k) {
    read_ok(a, fa);
    read_ok(b, fb);
    read_ok(other, fo);
    CHECK(fa.seq == k);
    CHECK(fb.seq == k);
    CHECK(fa.depth == fb.depth);
    CHECK(fa.amplitude == fb.amplitude);
    CHECK(fa.truth == fb.truth);
    CHECK(fa.truth_count == 5);
    CHECK(fa.depth != fo.depth);
  }
}

TEST_CASE("paced frames arrive at the configured rate", "[sim][timing]") {
  PhantomConfig c;
  c.width = c.height = 64;
  SimPhantom src(c);
  Frame f = make_frame(src);
  std::vector<std::int64_t> stamps;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 11; ++k) {
    read_ok(src, f);
    stamps.push_back(f.capture_ns);
  }
  const double elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  for (std::size_t k = 1; k < stamps.size(); ++k) CHECK(stamps[k] > stamps[k - 1]);
  const double mean_interval_ms = static_cast<double>(stamps.back() - stamps.front()) / 10.0 / 1e6;
  CHECK(mean_interval_ms > 45.0);
  CHECK(mean_interval_ms < 80.0);  // loose: a busy VM may oversleep, the schedule does not drift
  CHECK(elapsed_ms > 10 * 50.0 * 0.95);
}

TEST_CASE("a paced frame is rendered ahead and handed over at its slot", "[sim][timing]") {
  // Large frames, so that rendering one takes far longer than waking from a sleep.
  PhantomConfig c;
  c.width = c.height = 480;
  c.frame_rate_hz = 5.0;
  PhantomConfig unpaced = c;
  unpaced.realtime_pacing = false;
  SimPhantom timing(unpaced);
  Frame f = make_frame(timing);
  std::vector<double> render_ms;
  for (int k = 0; k < 5; ++k) {
    const std::int64_t t0 = monotonic_ns();
    read_ok(timing, f);
    render_ms.push_back(static_cast<double>(monotonic_ns() - t0) * 1e-6);
  }
  const std::vector<std::uint16_t> depth_5 = f.depth;  // frame 5, unpaced
  SimPhantom src(c);
  read_ok(src, f);  // the first frame comes at once, rendered after its slot
  std::vector<double> handover_ms;
  for (int k = 0; k < 5; ++k) {
    read_ok(src, f);
    handover_ms.push_back(static_cast<double>(monotonic_ns() - f.capture_ns) * 1e-6);
    if (f.seq == 5) CHECK(f.depth == depth_5);  // rendered ahead, the same frame
  }
  const double render = test::percentile(render_ms, 0.5), handover = test::percentile(handover_ms, 0.5);
  INFO("render " << render << " ms, capture to hand-over " << handover << " ms");
  REQUIRE(render > 2.0);   // else the comparison below says nothing
  CHECK(handover >= 0.0);  // never before its slot
  CHECK(handover < 0.5 * render);
}

TEST_CASE("a timeout shorter than the period returns kTimeout and loses no frame", "[sim][timing]") {
  PhantomConfig c;
  c.width = c.height = 32;
  c.frame_rate_hz = 2.0;  // a long period, so that scheduling hiccups cannot flip the outcome
  SimPhantom src(c);
  Frame f = make_frame(src);
  read_ok(src, f);  // the first frame comes at once
  const std::int64_t first_ns = f.capture_ns;
  CHECK(src.read(f, 20ms) == ReadStatus::kTimeout);
  read_ok(src, f);
  CHECK(f.seq == 2);
  CHECK(f.capture_ns - first_ns > 450'000'000);
}

TEST_CASE("unpaced reads return at once", "[sim][timing]") {
  PhantomConfig c = fast_config();
  c.width = c.height = 64;
  SimPhantom src(c);
  Frame f = make_frame(src);
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 40; ++k) read_ok(src, f);
  CHECK(std::chrono::steady_clock::now() - start < 1s);  // 2 s of session time
  CHECK(f.seq == 40);
}

TEST_CASE("truth channels follow the configured breathing", "[sim][truth]") {
  PhantomConfig c = fast_config();
  c.width = c.height = 32;  // truth does not depend on the image
  SimPhantom src(c);
  Frame f = make_frame(src);
  const int frames = 60 * 20;  // one minute
  std::vector<double> thorax, abdomen, v_thorax, v_abdomen, phase;
  for (int k = 0; k < frames; ++k) {
    read_ok(src, f);
    thorax.push_back(f.truth[0]);
    abdomen.push_back(f.truth[1]);
    v_thorax.push_back(f.truth[2]);
    v_abdomen.push_back(f.truth[3]);
    phase.push_back(f.truth[4]);
  }
  const auto [th_min, th_max] = std::minmax_element(thorax.begin(), thorax.end());
  const auto [ab_min, ab_max] = std::minmax_element(abdomen.begin(), abdomen.end());
  CHECK(*th_min >= 0.0);
  CHECK(*th_min < 0.05 * c.thorax_amplitude_mm);
  CHECK(*th_max > 0.9 * c.thorax_amplitude_mm);
  CHECK(*th_max < 1.15 * c.thorax_amplitude_mm);
  CHECK(*ab_min >= 0.0);
  CHECK(*ab_min < 0.05 * c.abdomen_amplitude_mm);
  CHECK(*ab_max > 0.9 * c.abdomen_amplitude_mm);
  CHECK(*ab_max < 1.15 * c.abdomen_amplitude_mm);

  int wraps = 0;
  for (std::size_t k = 0; k < phase.size(); ++k) {
    CHECK(phase[k] >= 0.0);
    CHECK(phase[k] < 1.0);
    if (k > 0 && phase[k] < phase[k - 1]) ++wraps;
    // Phase 0 is end of inhale: the crest; phase 0.5 is full exhale.
    if (phase[k] < 0.03 || phase[k] > 0.97) CHECK(thorax[k] > 0.75 * c.thorax_amplitude_mm);
    if (std::abs(phase[k] - 0.5) < 0.1) CHECK(thorax[k] < 0.05 * c.thorax_amplitude_mm);
  }
  CHECK(wraps >= 13);  // 15 bpm for a minute, with cycle-to-cycle variation
  CHECK(wraps <= 17);

  // Volumes move with the displacements, by a plausible tidal volume.
  CHECK(test::pearson(thorax, v_thorax) > 0.9999);
  CHECK(test::pearson(abdomen, v_abdomen) > 0.9999);
  const double tidal_thorax_ml =
      *std::max_element(v_thorax.begin(), v_thorax.end()) - *std::min_element(v_thorax.begin(), v_thorax.end());
  CHECK(tidal_thorax_ml > 50.0);
  CHECK(tidal_thorax_ml < 500.0);
  CHECK(v_thorax.front() > 10'000.0);  // ~19 l of torso above the couch
  CHECK(v_thorax.front() < 30'000.0);

  // The abdomen lags the chest by abdomen_lag_s (4 frames at 20 Hz).
  int best_lag = 0;
  double best_corr = -2.0;
  for (int lag = -10; lag <= 10; ++lag) {
    std::vector<double> a, b;
    for (int k = 20; k < frames - 20; ++k) {
      a.push_back(thorax[static_cast<std::size_t>(k)]);
      b.push_back(abdomen[static_cast<std::size_t>(k + lag)]);
    }
    const double r = test::pearson(a, b);
    if (r > best_corr) {
      best_corr = r;
      best_lag = lag;
    }
  }
  CHECK(best_lag == 4);
}

TEST_CASE("reprojected couch and floor lie on their planes", "[sim][geometry]") {
  SECTION("noise free: within the depth quantisation") {
    SimPhantom src(noise_free_config());
    const RayTable rays(src.intrinsics());
    Frame f = make_frame(src);
    read_ok(src, f);
    std::vector<Eigen::Vector3d> couch_cam;
    double max_couch_dz = 0.0, max_floor_dz = 0.0;
    int floor_points = 0;
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
      if (f.depth[i] == 0) continue;
      const Eigen::Vector3d w = world_point(src, rays, f, i);
      const double ay = std::abs(w.y());
      if (ay > 200.0 && ay < 255.0 && std::abs(w.x()) < 400.0) {
        max_couch_dz = std::max(max_couch_dz, std::abs(w.z()));
        couch_cam.push_back(rays.ray(i).cast<double>() * (f.depth[i] * 0.25));
      } else if (ay > 330.0) {
        max_floor_dz = std::max(max_floor_dz, std::abs(w.z() - PhantomScene::floor_z_mm));
        ++floor_points;
      }
    }
    REQUIRE(couch_cam.size() > 1000);
    REQUIRE(floor_points > 1000);
    CHECK(max_couch_dz < 0.3);
    CHECK(max_floor_dz < 0.3);
    CHECK(rms_plane_residual_mm(couch_cam) < 0.15);

    // The torso top under the camera is about 205-225 mm above the couch.
    const Eigen::Vector3d top = world_point(src, rays, f, pixel_looking_at(src, {0.0, 0.0, 210.0}));
    CHECK(top.z() > 200.0);
    CHECK(top.z() < 235.0);
  }

  SECTION("with noise: within the noise") {
    SimPhantom src(fast_config());
    const RayTable rays(src.intrinsics());
    Frame f = make_frame(src);
    read_ok(src, f);
    std::vector<Eigen::Vector3d> couch_cam;
    double mean_z = 0.0;
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
      if (f.depth[i] == 0) continue;
      const Eigen::Vector3d w = world_point(src, rays, f, i);
      const double ay = std::abs(w.y());
      if (ay > 205.0 && ay < 255.0 && std::abs(w.x()) < 400.0 && std::abs(w.z()) < 50.0) {
        couch_cam.push_back(rays.ray(i).cast<double>() * (f.depth[i] * 0.25));
        mean_z += w.z();
      }
    }
    REQUIRE(couch_cam.size() > 1000);
    mean_z /= static_cast<double>(couch_cam.size());
    const double rms = rms_plane_residual_mm(couch_cam);
    CHECK(rms > 3.0);  // noise_mm_at_ref = 6 on the couch, a little more off-axis
    CHECK(rms < 10.0);
    CHECK(std::abs(mean_z) < 1.0);
  }
}

TEST_CASE("the rendered thorax crest rises by the truth displacement", "[sim][geometry]") {
  SimPhantom src(noise_free_config());
  const RayTable rays(src.intrinsics());
  Frame f = make_frame(src);
  const std::size_t crest = pixel_looking_at(src, {PhantomScene::thorax_crest_x_mm, 0.0, 225.0});
  const std::size_t abdomen = pixel_looking_at(src, {PhantomScene::abdomen_crest_x_mm, 0.0, 205.0});
  std::vector<double> crest_z, truth_thorax, belly_z, truth_abdomen;
  for (int k = 0; k < 100; ++k) {
    read_ok(src, f);
    crest_z.push_back(world_point(src, rays, f, crest).z());
    belly_z.push_back(world_point(src, rays, f, abdomen).z());
    truth_thorax.push_back(f.truth[0]);
    truth_abdomen.push_back(f.truth[1]);
  }
  CHECK(test::pearson(crest_z, truth_thorax) > 0.99);
  CHECK(test::pearson(belly_z, truth_abdomen) > 0.99);
  // Relative to exhale the surface point rises by the displacement (the pixel sees almost
  // the crest point itself; quantisation 0.25 mm along the ray).
  const auto i_min =
      static_cast<std::size_t>(std::min_element(truth_thorax.begin(), truth_thorax.end()) - truth_thorax.begin());
  const auto i_max =
      static_cast<std::size_t>(std::max_element(truth_thorax.begin(), truth_thorax.end()) - truth_thorax.begin());
  CHECK(crest_z[i_max] - crest_z[i_min] == Approx(truth_thorax[i_max] - truth_thorax[i_min]).margin(0.35));
}

TEST_CASE("noise rises as the amplitude falls; flying pixels and dropouts appear", "[sim][noise]") {
  SECTION("temporal noise: couch vs floor") {
    SimPhantom src(fast_config());
    Frame f = make_frame(src);
    const std::size_t couch = pixel_looking_at(src, {0.0, 235.0, 0.0});
    const std::size_t floor = pixel_looking_at(src, {0.0, 600.0, PhantomScene::floor_z_mm});
    std::vector<double> dc, df;
    int invalid = 0;
    for (int k = 0; k < 60; ++k) {
      read_ok(src, f);
      if (f.depth[couch] != 0) dc.push_back(f.depth[couch] * 0.25);
      if (f.depth[floor] != 0) df.push_back(f.depth[floor] * 0.25);
      invalid += static_cast<int>(std::count(f.depth.begin(), f.depth.end(), std::uint16_t{0}));
    }
    const auto sd = [](const std::vector<double>& x) {
      const double m = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
      double s = 0.0;
      for (double v : x) s += (v - m) * (v - m);
      return std::sqrt(s / static_cast<double>(x.size() - 1));
    };
    REQUIRE(dc.size() > 50);
    REQUIRE(df.size() > 50);
    CHECK(sd(dc) > 4.0);
    CHECK(sd(dc) < 9.0);
    CHECK(sd(df) > 2.5 * sd(dc));
    CHECK(invalid > 60 * 40);  // dropouts (0.2 % of 40000) plus grazing flanks
  }

  SECTION("flying pixels sit between the two sides of a depth edge") {
    PhantomConfig c = noise_free_config();
    SimPhantom clean(c);
    c.flying_pixel_share = 1.0;
    SimPhantom flying(c);
    Frame fc = make_frame(clean), ff = make_frame(flying);
    read_ok(clean, fc);
    read_ok(flying, ff);
    int changed = 0, judged = 0;
    for (int v = 1; v + 1 < fc.height; ++v) {
      for (int u = 1; u + 1 < fc.width; ++u) {
        const std::size_t i = fc.index(u, v);
        if (fc.depth[i] == ff.depth[i] || ff.depth[i] == 0 || fc.depth[i] == 0) continue;
        ++changed;
        // Grazing flanks are invalid in the clean frame but still have a depth that a
        // flying pixel can mix with: judge only pixels whose neighbours are all valid.
        const std::size_t w = static_cast<std::size_t>(fc.width);
        const std::size_t neighbours[] = {i - 1, i + 1, i - w, i + w};
        if (std::any_of(std::begin(neighbours), std::end(neighbours), [&](std::size_t j) { return fc.depth[j] == 0; }))
          continue;
        ++judged;
        std::uint16_t lo = fc.depth[i], hi = fc.depth[i];
        for (const std::size_t j : neighbours) {
          lo = std::min(lo, fc.depth[j]);
          hi = std::max(hi, fc.depth[j]);
        }
        CHECK(hi - lo > 160);  // an edge (> 40 mm)
        CHECK(ff.depth[i] >= lo);
        CHECK(ff.depth[i] <= hi);
      }
    }
    CHECK(changed > 100);  // the torso silhouette, head, thighs
    CHECK(judged > 20);
  }
}

TEST_CASE("stop fault: timeouts for ever", "[sim][fault]") {
  SECTION("configured") {
    PhantomConfig c = fast_config();
    c.width = c.height = 32;
    c.stop_after_s = 0.5;
    SimPhantom src(c);
    Frame f = make_frame(src);
    for (int k = 0; k < 10; ++k) read_ok(src, f);  // session time 0 .. 0.45 s
    for (int k = 0; k < 3; ++k) {
      const auto start = std::chrono::steady_clock::now();
      CHECK(src.read(f, 20ms) == ReadStatus::kTimeout);
      CHECK(std::chrono::steady_clock::now() - start >= 19ms);
    }
    CHECK(f.seq == 10);
  }
  SECTION("injected at run time, permanent") {
    PhantomConfig c = fast_config();
    c.width = c.height = 32;
    SimPhantom src(c);
    Frame f = make_frame(src);
    read_ok(src, f);
    src.inject_fault(SimPhantom::Fault::kStop);
    CHECK(src.read(f, 5ms) == ReadStatus::kTimeout);
    src.inject_fault(SimPhantom::Fault::kNone);
    CHECK(src.read(f, 5ms) == ReadStatus::kTimeout);
  }
}

TEST_CASE("unplug file: faults while it exists, reopen fails until it is removed", "[sim][fault]") {
  PhantomConfig c = fast_config();
  c.width = c.height = 32;
  c.unplug_file = "/tmp/respgate-test-sim-unplug-" + std::to_string(getpid());
  std::remove(c.unplug_file.c_str());
  SimPhantom src(c);
  Frame f = make_frame(src);
  read_ok(src, f);
  read_ok(src, f);
  CHECK(src.reopen());  // plugged in: a reopen succeeds, frames go on
  read_ok(src, f);
  CHECK(f.seq == 3);

  std::FILE* unplug = std::fopen(c.unplug_file.c_str(), "w");
  REQUIRE(unplug);
  std::fclose(unplug);
  // The watcher looks every 20 ms.
  ReadStatus st = ReadStatus::kFrame;
  for (int k = 0; k < 100 && st == ReadStatus::kFrame; ++k) {
    st = src.read(f, 1s);
    if (st == ReadStatus::kFrame) std::this_thread::sleep_for(5ms);
  }
  CHECK(st == ReadStatus::kFault);
  const std::uint64_t last_seq = f.seq;
  CHECK(src.read(f, 1s) == ReadStatus::kFault);
  CHECK_FALSE(src.reopen());
  CHECK(src.read(f, 1s) == ReadStatus::kFault);

  std::remove(c.unplug_file.c_str());
  // The handle stays dead after the cable is back, until the source is reopened.
  std::this_thread::sleep_for(60ms);
  CHECK(src.read(f, 1s) == ReadStatus::kFault);
  CHECK(src.reopen());
  read_ok(src, f);
  CHECK(f.seq == last_seq + 1);
}

TEST_CASE("garbage fault: random frames, truth still valid", "[sim][fault]") {
  PhantomConfig c = fast_config();
  SimPhantom twin(c);
  c.garbage_after_s = 0.1;  // from seq 3
  SimPhantom src(c);
  Frame fg = make_frame(src), ft = make_frame(twin);
  const auto differing = [&] {
    int n = 0;
    for (std::size_t i = 0; i < fg.pixel_count(); ++i) n += std::abs(fg.depth[i] - ft.depth[i]) > 400 ? 1 : 0;
    return static_cast<double>(n) / static_cast<double>(fg.pixel_count());
  };
  for (int k = 1; k <= 5; ++k) {
    read_ok(src, fg);
    read_ok(twin, ft);
    CHECK(fg.truth == ft.truth);
    if (k <= 2)
      CHECK(fg.depth == ft.depth);
    else
      CHECK(differing() > 0.9);
  }

  SECTION("injected at run time and cleared again") {
    SimPhantom a(fast_config()), b(fast_config());
    Frame fa = make_frame(a), fb = make_frame(b);
    a.inject_fault(SimPhantom::Fault::kGarbage);
    read_ok(a, fa);
    read_ok(b, fb);
    CHECK(fa.depth != fb.depth);
    a.inject_fault(SimPhantom::Fault::kNone);
    read_ok(a, fa);
    read_ok(b, fb);
    CHECK(fa.seq == 2);
    CHECK(fa.depth == fb.depth);  // each frame is a function of (config, seq) only
  }
}

TEST_CASE("a frame of the wrong size is refused", "[sim]") {
  PhantomConfig c = fast_config();
  c.width = c.height = 32;
  SimPhantom src(c);
  Frame f;
  CHECK(src.read(f, 10ms) == ReadStatus::kFault);
  f.resize(32, 31);
  CHECK(src.read(f, 10ms) == ReadStatus::kFault);
  f.resize(32, 32);
  f.amplitude.clear();
  CHECK(src.read(f, 10ms) == ReadStatus::kFault);
}

TEST_CASE("read() does not allocate", "[sim][realtime]") {
  PhantomConfig c = fast_config();
  SimPhantom src(c);
  Frame f = make_frame(src);
  read_ok(src, f);  // warm up
  const std::uint16_t* depth = f.depth.data();
  const std::uint16_t* amplitude = f.amplitude.data();
  t_allocations = 0;
  t_count_allocations = true;
  ReadStatus statuses[4];
  for (auto& s : statuses) s = src.read(f, 1s);
  src.inject_fault(SimPhantom::Fault::kGarbage);
  const ReadStatus garbage = src.read(f, 1s);
  src.inject_fault(SimPhantom::Fault::kStop);
  const ReadStatus stopped = src.read(f, 1ms);
  t_count_allocations = false;
  for (auto s : statuses) CHECK(s == ReadStatus::kFrame);
  CHECK(garbage == ReadStatus::kFrame);
  CHECK(stopped == ReadStatus::kTimeout);
#ifndef RESPGATE_TEST_SANITIZED
  CHECK(t_allocations == 0);
  t_count_allocations = true;  // the counter itself works
  const auto probe = std::make_unique<int>(1);
  t_count_allocations = false;
  CHECK(t_allocations == 1);
#endif
  CHECK(f.depth.data() == depth);
  CHECK(f.amplitude.data() == amplitude);
}

TEST_CASE("a 640x480 camera works", "[sim]") {
  PhantomConfig c = fast_config();
  c.width = 640;
  c.height = 480;
  SimPhantom src(c);
  Frame f = make_frame(src);
  read_ok(src, f);
  const auto valid = std::count_if(f.depth.begin(), f.depth.end(), [](std::uint16_t d) { return d != 0; });
  CHECK(static_cast<double>(valid) > 0.9 * static_cast<double>(f.pixel_count()));
  const RayTable rays(src.intrinsics());
  const Eigen::Vector3d top = world_point(src, rays, f, pixel_looking_at(src, {0.0, 0.0, 210.0}));
  CHECK(top.z() == Approx(210.0).margin(30.0));
}

// Render time, not run by default: test_sim_phantom "[.bench]"
TEST_CASE("render time per frame", "[.bench]") {
  for (const auto& [w, h] : {std::pair{200, 200}, std::pair{640, 480}}) {
    PhantomConfig c = fast_config();
    c.width = w;
    c.height = h;
    SimPhantom src(c);
    Frame f = make_frame(src);
    const int frames = w == 200 ? 400 : 100;
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < frames; ++k) read_ok(src, f);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::printf("render %dx%d: %.3f ms per frame (%d frames)\n", w, h, ms / frames, frames);
  }
}

}  // namespace respgate
