// ToF decode (known answers, wrap-around, saturation), the phantom's raw-sample mode, the
// Kochanek-Bartels spline, the distance calibration file and its effect.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numbers>
#include <random>

#include "core/pipeline/pipeline.hpp"
#include "core/tof/distance_calibration.hpp"
#include "core/tof/tof_decode.hpp"
#include "drivers/calibration/calibration_file.hpp"
#include "drivers/sim/sim_calibration.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "tests/support/allocation_counter.hpp"

using namespace respgate;

namespace {

RawPhaseFrame one_pixel(const TofSamples& s, double f_hz = 20e6) {
  RawPhaseFrame raw;
  raw.resize(1, 1);
  raw.modulation_hz = f_hz;
  for (int k = 0; k < 4; ++k)
    raw.samples[static_cast<std::size_t>(k)][0] = static_cast<std::uint16_t>(std::lround(s.c[k]));
  return raw;
}

std::string temp_path(const char* name) { return std::string("/tmp/respgate_test_tof_") + name; }

}  // namespace

TEST_CASE("tof: unambiguous range is c / (2 f)") {
  CHECK(unambiguous_range_mm(20e6) == Approx(7494.8).epsilon(1e-5));
  CHECK(unambiguous_range_mm(10e6) == Approx(14989.6).epsilon(1e-5));
}

TEST_CASE("tof: decode_pixel known answers") {
  // c_k = B + A cos(phi + k pi/2): phi = 90 deg -> c = (B, B - A, B, B + A).
  const TofPixel p = decode_pixel(1000, 600, 1000, 1400, 20e6);
  CHECK(p.phase_rad == Approx(std::numbers::pi / 2));
  CHECK(p.amplitude == Approx(400.0));  // our convention: sqrt(I^2 + Q^2) / 2
  CHECK(p.offset == Approx(1000.0));
  CHECK(p.distance_mm == Approx(7494.8 / 4).epsilon(1e-5));
  // phi = 0: c0 - c2 = 2A, Q = 0.
  const TofPixel z = decode_pixel(1500, 1000, 500, 1000, 20e6);
  CHECK(z.phase_rad == Approx(0.0).margin(1e-12));
  CHECK(z.amplitude == Approx(500.0));
  CHECK(z.distance_mm == Approx(0.0).margin(1e-9));
  // phi = 270 deg maps to [0, 2 pi), not -90 deg.
  const TofPixel m = decode_pixel(1000, 1400, 1000, 600, 20e6);
  CHECK(m.phase_rad == Approx(1.5 * std::numbers::pi));
  CHECK(m.distance_mm == Approx(0.75 * 7494.8).epsilon(1e-5));
}

TEST_CASE("tof: encode then decode gives back distance and amplitude") {
  for (const double d : {10.0, 500.0, 1234.5, 3000.0, 7000.0}) {
    for (const double a : {50.0, 1000.0, 8000.0}) {
      const TofSamples s = encode_pixel(d, a, 400 + a, 20e6);
      const TofPixel p = decode_pixel(s.c[0], s.c[1], s.c[2], s.c[3], 20e6);
      CHECK(p.distance_mm == Approx(d).margin(1e-6));
      CHECK(p.amplitude == Approx(a).margin(1e-6));
      CHECK(p.offset == Approx(400 + a).margin(1e-6));
    }
  }
}

TEST_CASE("tof: decode() of a frame, u16 quantised") {
  const TofSamples s = encode_pixel(1300.0, 3000.0, 3400.0, 20e6);
  const RawPhaseFrame raw = one_pixel(s);
  Frame f;
  f.resize(1, 1);
  TofDecodeParams params;
  REQUIRE(decode(raw, params, f));
  // Sample rounding (<= 0.5 LSB of 3000 amplitude) moves the phase by < 2e-4 rad: < 0.25 mm.
  CHECK(f.depth[0] * 0.25 == Approx(1300.0).margin(0.5));
  CHECK(f.amplitude[0] == Approx(3000).margin(1));
  CHECK(f.depth_unit_mm == 0.25f);
}

TEST_CASE("tof: distances beyond the unambiguous range wrap around") {
  const double range = unambiguous_range_mm(20e6);
  Frame f;
  f.resize(1, 1);
  // Just below the range: decoded near the range.
  {
    const RawPhaseFrame raw = one_pixel(encode_pixel(range - 20.0, 5000.0, 6000.0, 20e6));
    REQUIRE(decode(raw, {}, f));
    CHECK(f.depth[0] * 0.25 == Approx(range - 20.0).margin(1.0));
  }
  // Just beyond: wraps to a few mm.
  {
    const RawPhaseFrame raw = one_pixel(encode_pixel(range + 30.0, 5000.0, 6000.0, 20e6));
    REQUIRE(decode(raw, {}, f));
    CHECK(f.depth[0] * 0.25 == Approx(30.0).margin(1.0));
  }
  // At 10 MHz the same distance does not wrap.
  {
    const RawPhaseFrame raw = one_pixel(encode_pixel(range + 30.0, 5000.0, 6000.0, 10e6), 10e6);
    REQUIRE(decode(raw, {}, f));
    CHECK(f.depth[0] * 0.25 == Approx(range + 30.0).margin(1.0));
  }
}

TEST_CASE("tof: saturated and dark pixels are invalid") {
  Frame f;
  f.resize(1, 1);
  TofDecodeParams params;
  params.min_amplitude = 100.0;
  RawPhaseFrame raw = one_pixel(encode_pixel(1000.0, 3000.0, 3400.0, 20e6));
  raw.samples[2][0] = 65535;  // one clipped sample
  REQUIRE(decode(raw, params, f));
  CHECK(f.depth[0] == 0);
  CHECK(f.amplitude[0] == 0);
  params.saturation_level = 20000;                               // a sensor that clips earlier
  raw = one_pixel(encode_pixel(1000.0, 9000.0, 14000.0, 20e6));  // c3 = 20690
  REQUIRE(decode(raw, params, f));
  CHECK(f.depth[0] == 0);
  raw = one_pixel(encode_pixel(1000.0, 60.0, 400.0, 20e6));  // too dark
  REQUIRE(decode(raw, params, f));
  CHECK(f.depth[0] == 0);
  CHECK(f.amplitude[0] == Approx(60).margin(1));      // the amplitude is still reported
  raw = one_pixel(TofSamples{{500, 500, 500, 500}});  // no modulation at all
  params.min_amplitude = 0.0;
  REQUIRE(decode(raw, params, f));
  CHECK(f.depth[0] == 0);
}

TEST_CASE("tof: decode() refuses mismatched sizes and a bad frequency") {
  RawPhaseFrame raw;
  raw.resize(4, 3);
  Frame f;
  f.resize(3, 4);
  CHECK_FALSE(decode(raw, {}, f));
  f.resize(4, 3);
  raw.modulation_hz = 0.0;
  CHECK_FALSE(decode(raw, {}, f));
  raw.modulation_hz = 20e6;
  CHECK(decode(raw, {}, f));
}

TEST_CASE("tof: the phantom in raw mode decodes through core, noise falls with amplitude") {
  PhantomConfig pc;
  pc.width = pc.height = 80;
  pc.realtime_pacing = false;
  pc.raw_phase = true;
  pc.scene = "board";
  pc.board_distance_mm = 1200.0;
  pc.dropout_share = 0.0;
  SimPhantom ph(pc);
  REQUIRE(ph.last_raw_phase() != nullptr);
  const auto levels = ph.board_levels();
  REQUIRE(levels.size() == 80u * 80u);
  const RayTable rays(ph.intrinsics());
  Frame f;
  f.resize(80, 80);
  constexpr int kFrames = 30;
  std::vector<double> sum(f.pixel_count()), sum2(f.pixel_count());
  for (int k = 0; k < kFrames; ++k) {
    REQUIRE(ph.read(f, std::chrono::seconds(1)) == ReadStatus::kFrame);
    const RawPhaseFrame* raw = ph.last_raw_phase();
    REQUIRE(raw->seq == f.seq);
    // The frame is exactly core's decode of the exposed raw samples.
    Frame again;
    again.resize(80, 80);
    TofDecodeParams params;
    params.min_amplitude = 0.05 * 10000.0 * 0.5 / (1.3 * 1.3);
    REQUIRE(decode(*raw, params, again));
    CHECK(again.depth == f.depth);
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
      REQUIRE(f.depth[i] != 0);
      const double e = f.depth[i] * 0.25 - 1200.0 / static_cast<double>(rays.ray(i).z());
      sum[i] += e;
      sum2[i] += e * e;
    }
  }
  // Unbiased (no intensity bias), noise of the darkest stripe well above the brightest.
  double mean_dark = 0, var_dark = 0, var_bright = 0, n_dark = 0, n_bright = 0;
  for (std::size_t i = 0; i < f.pixel_count(); ++i) {
    const double m = sum[i] / kFrames, v = sum2[i] / kFrames - m * m;
    if (levels[i] == 0) mean_dark += m, var_dark += v, ++n_dark;
    if (levels[i] == 7) var_bright += v, ++n_bright;
  }
  REQUIRE(n_dark > 0);
  REQUIRE(n_bright > 0);
  CHECK(std::abs(mean_dark / n_dark) < 2.0);
  const double sd_dark = std::sqrt(var_dark / n_dark), sd_bright = std::sqrt(var_bright / n_bright);
  // Depth sigma = 6 mm * 2958 / amplitude: ~26 mm on albedo 0.08 at 1.2 m, ~2.3 mm on 0.92.
  CHECK(sd_dark == Approx(6.0 * 2958.6 / (10000 * 0.08 / 1.44)).epsilon(0.25));
  CHECK(sd_dark > 6.0 * sd_bright);
  pc.raw_phase = false;
  SimPhantom off(pc);
  CHECK(off.last_raw_phase() == nullptr);
}

TEST_CASE("tof: the pipeline runs on the raw-sample phantom (patient scene)") {
  PhantomConfig pc;
  pc.realtime_pacing = false;
  pc.raw_phase = true;
  pc.seed = 5;
  SimPhantom ph(pc);
  Pipeline pipeline(ph.intrinsics(), PipelineConfig{});
  Frame f;
  f.resize(pc.width, pc.height);
  FrameResult r;
  std::vector<double> sig, truth;
  for (int k = 0; k < 200; ++k) {
    REQUIRE(ph.read(f, std::chrono::seconds(1)) == ReadStatus::kFrame);
    pipeline.process(f, true, 0, r);
    if (pipeline.geometry() && r.region_count == 2) {
      sig.push_back(r.regions[1].displacement_mm);
      truth.push_back(r.truth[1]);
    }
  }
  REQUIRE(pipeline.geometry().has_value());
  REQUIRE(sig.size() > 150);
  double ms = 0, mt = 0;
  for (std::size_t i = 0; i < sig.size(); ++i) ms += sig[i], mt += truth[i];
  ms /= static_cast<double>(sig.size()), mt /= static_cast<double>(sig.size());
  double sst = 0, ss = 0, tt = 0;
  for (std::size_t i = 0; i < sig.size(); ++i)
    sst += (sig[i] - ms) * (truth[i] - mt), ss += (sig[i] - ms) * (sig[i] - ms),
        tt += (truth[i] - mt) * (truth[i] - mt);
  CHECK(sst / std::sqrt(ss * tt) > 0.9);
}

TEST_CASE("calibration: Kochanek-Bartels (T = C = B = 0) is Catmull-Rom, clamped") {
  const float x[] = {0, 1, 2, 3, 4};
  const float y[] = {0, 1, 4, 9, 16};
  for (int k = 0; k < 5; ++k) CHECK(kochanek_bartels(x, y, 5, x[k]) == Approx(y[k]));
  // Uniform Catmull-Rom midpoint of segment 1..2: (-p0 + 9 p1 + 9 p2 - p3) / 16.
  CHECK(kochanek_bartels(x, y, 5, 1.5) == Approx((-0.0 + 9 * 1 + 9 * 4 - 9) / 16.0));
  CHECK(kochanek_bartels(x, y, 5, -3.0) == Approx(0.0));
  CHECK(kochanek_bartels(x, y, 5, 10.0) == Approx(16.0));
  // Linear data is reproduced exactly, also with uneven knots and in the end segments.
  const float xu[] = {100, 150, 400, 420, 1000};
  float yu[5];
  for (int k = 0; k < 5; ++k) yu[k] = 3.0f - 0.01f * xu[k];
  for (const double at : {101.0, 140.0, 300.0, 410.0, 700.0, 999.0})
    CHECK(kochanek_bartels(xu, yu, 5, at) == Approx(3.0 - 0.01 * at).margin(1e-4));
  // C1 across a knot with uneven spacing: one-sided slopes agree.
  const float yq[] = {0, 2, 1, 5, 3};
  const double h = 1e-3;
  const double left = (kochanek_bartels(xu, yq, 5, 400.0) - kochanek_bartels(xu, yq, 5, 400.0 - h)) / h;
  const double right = (kochanek_bartels(xu, yq, 5, 400.0 + h) - kochanek_bartels(xu, yq, 5, 400.0)) / h;
  CHECK(left == Approx(right).epsilon(1e-2));
}

TEST_CASE("calibration: CRC-32 check value") {
  const char* s = "123456789";
  CHECK(crc32(reinterpret_cast<const std::uint8_t*>(s), 9) == 0xCBF43926U);
}

TEST_CASE("calibration: apply subtracts kappa, interpolating in distance; allocation-free") {
  DistanceCalibration cal(20, 10, 10, 2, 2);
  for (int b = 0; b < 2; ++b) {
    cal.layer_distance_mm(b, 0) = 1000.0f;
    cal.layer_distance_mm(b, 1) = 2000.0f;
    for (int l = 0; l < 2; ++l) {
      cal.knot_amplitude(b, l)[0] = 100.0f;
      cal.knot_amplitude(b, l)[1] = 1100.0f;
      cal.knot_kappa_mm(b, l)[0] = l == 0 ? 20.0f : 40.0f;
      cal.knot_kappa_mm(b, l)[1] = l == 0 ? 10.0f : 20.0f;
    }
  }
  cal.pixel_offset_mm()[cal.pixel_offset_mm().size() - 1] = 1.0f;
  REQUIRE(cal.check().empty());
  // Two knots: the spline is linear. Amplitude 600, distance 1500: (15 + 30) / 2 = 22.5.
  CHECK(cal.kappa_mm(3, 3, 600.0, 1500.0) == Approx(22.5));
  CHECK(cal.kappa_mm(3, 3, 5000.0, 500.0) == Approx(10.0));    // clamped both ways
  CHECK(cal.kappa_mm(19, 9, 5000.0, 9000.0) == Approx(21.0));  // + the pixel offset
  cal.prepare();  // as load() and the builder leave it: apply() uses the precomputed segments
  CHECK(cal.prepared_kappa_mm(3, 3, 600.0, 1500.0) == Approx(22.5));
  CHECK(cal.prepared_kappa_mm(19, 9, 5000.0, 9000.0) == Approx(21.0));
  Frame f;
  f.resize(20, 10);
  for (std::size_t i = 0; i < f.pixel_count(); ++i) f.depth[i] = 6000, f.amplitude[i] = 600;  // 1500 mm
  f.depth[5] = 0;
#ifndef RESPGATE_TEST_SANITIZED
  t_allocations = 0;
  t_count_allocations = true;
#endif
  REQUIRE(cal.apply(f));
#ifndef RESPGATE_TEST_SANITIZED
  t_count_allocations = false;
  CHECK(t_allocations == 0);
#endif
  CHECK(f.depth[0] == 6000 - 90);  // 22.5 mm = 90 LSB
  CHECK(f.depth[5] == 0);          // invalid stays invalid
  Frame other;
  other.resize(10, 20);
  CHECK_FALSE(cal.apply(other));
}

TEST_CASE("calibration: the precomputed segments give the direct evaluation's kappa within 1e-3 mm") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  double worst = 0.0;
  long compared = 0, pixels = 0, same = 0, within_one = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int w = 1 + static_cast<int>(uni(rng) * 50), h = 1 + static_cast<int>(uni(rng) * 40);
    const int block = 1 + static_cast<int>(uni(rng) * 15), levels = 2 + static_cast<int>(uni(rng) * 15);
    const int layers = 1 + static_cast<int>(uni(rng) * 4);
    DistanceCalibration cal(w, h, block, levels, layers);
    for (int b = 0; b < cal.blocks_x() * cal.blocks_y(); ++b) {
      double d = 600.0 + 400.0 * uni(rng);
      for (int l = 0; l < layers; ++l) {
        cal.layer_distance_mm(b, l) = static_cast<float>(d);
        d += 50.0 + 400.0 * uni(rng);
        double a = 20.0 + 200.0 * uni(rng);
        for (int k = 0; k < levels; ++k) {
          cal.knot_amplitude(b, l)[k] = static_cast<float>(a);
          a += (uni(rng) < 0.2 ? 1.0 : 50.0) + 800.0 * uni(rng) * uni(rng);  // very uneven spacing
          cal.knot_kappa_mm(b, l)[k] = static_cast<float>(-60.0 + 120.0 * uni(rng));
        }
      }
    }
    for (float& o : cal.pixel_offset_mm()) o = static_cast<float>(-5.0 + 10.0 * uni(rng));
    REQUIRE(cal.check().empty());
    CHECK_FALSE(cal.prepared());  // filled by hand
    DistanceCalibration direct = cal;
    cal.prepare();
    REQUIRE(cal.prepared());
    for (int k = 0; k < 400; ++k) {
      const int u = static_cast<int>(uni(rng) * w), v = static_cast<int>(uni(rng) * h);
      const int b = (v / block) * cal.blocks_x() + u / block;
      // Amplitudes and distances inside, outside and exactly at the knots and layers.
      double a = 10.0 + 12000.0 * uni(rng) * uni(rng), d = 400.0 + 2500.0 * uni(rng);
      if (k % 4 == 1) a = cal.knot_amplitude(b, 0)[static_cast<int>(uni(rng) * levels)];
      if (k % 4 == 2) d = cal.layer_distance_mm(b, static_cast<int>(uni(rng) * layers));
      const double expect = direct.kappa_mm(u, v, a, d), got = cal.prepared_kappa_mm(u, v, a, d);
      worst = std::max(worst, std::abs(expect - got));
      CHECK(std::abs(expect - got) <= 1e-3);
      ++compared;
    }
    // apply(): the prepared table against the direct evaluation, on a random frame.
    Frame f;
    f.resize(w, h);
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
      f.depth[i] = uni(rng) < 0.1 ? 0 : static_cast<std::uint16_t>(1600.0 + 9000.0 * uni(rng));
      f.amplitude[i] = static_cast<std::uint16_t>(5000.0 * uni(rng) * uni(rng));
    }
    Frame g = f;
    REQUIRE(cal.apply(f));
    REQUIRE(direct.apply(g));
    for (std::size_t i = 0; i < f.pixel_count(); ++i) {
      ++pixels;
      same += f.depth[i] == g.depth[i];
      within_one += std::abs(static_cast<int>(f.depth[i]) - static_cast<int>(g.depth[i])) <= 1;
    }
  }
  std::printf(
      "test_tof: prepared calibration: largest kappa difference %.3g mm over %ld points; apply(): %ld of %ld pixels "
      "identical\n",
      worst, compared, same, pixels);
  CHECK(worst <= 1e-3);
  CHECK(within_one == pixels);
  CHECK(static_cast<double>(same) >= 0.999 * static_cast<double>(pixels));
}

TEST_CASE("calibration: changing the table after prepare() falls back to the direct evaluation") {
  DistanceCalibration cal(20, 10, 10, 2, 1);
  REQUIRE(cal.prepared());  // the neutral table
  CHECK(cal.prepared_kappa_mm(3, 3, 1500.0, 1000.0) == Approx(0.0));
  for (int b = 0; b < 2; ++b) cal.knot_kappa_mm(b, 0)[0] = 10.0f, cal.knot_kappa_mm(b, 0)[1] = 20.0f;
  CHECK_FALSE(cal.prepared());
  CHECK(cal.prepared_kappa_mm(3, 3, 1500.0, 1000.0) == Approx(15.0));
  Frame f;
  f.resize(20, 10);
  for (std::size_t i = 0; i < f.pixel_count(); ++i) f.depth[i] = 4000, f.amplitude[i] = 1500;
  Frame g = f;
  REQUIRE(cal.apply(f));
  CHECK(f.depth[7] == 4000 - 60);  // 15 mm
  cal.prepare();
  REQUIRE(cal.apply(g));
  CHECK(g.depth == f.depth);
  // load() and from_bytes() give a prepared table.
  std::string error;
  const auto back = DistanceCalibration::from_bytes(cal.to_bytes(), error);
  REQUIRE(back.has_value());
  CHECK(back->prepared());
}

TEST_CASE("calibration: file round trip, and every corruption is refused with a reason") {
  DistanceCalibration cal(30, 20, 8, 8, 3);
  for (int k = 0; k < 8; ++k) cal.knot_kappa_mm(5, 1)[k] = static_cast<float>(k) * 1.5f;
  cal.pixel_offset_mm()[17] = -2.5f;
  const std::string path = temp_path("ok.rgcal");
  std::string error;
  REQUIRE(save_distance_calibration(cal, path, error));
  const auto back = load_distance_calibration(path, error);
  REQUIRE(back.has_value());
  CHECK(back->to_bytes() == cal.to_bytes());
  CHECK(back->blocks_x() == 4);
  CHECK(back->blocks_y() == 3);

  const std::vector<std::uint8_t> good = cal.to_bytes();
  const auto refused = [&](std::vector<std::uint8_t> bytes, const std::string& expect) {
    std::string why;
    const auto r = DistanceCalibration::from_bytes(bytes, why);
    CHECK_FALSE(r.has_value());
    CHECK_THAT(why, Catch::Contains(expect));
  };
  refused({}, "too short");
  refused(std::vector<std::uint8_t>(good.begin(), good.begin() + 40), "does not match its header");
  auto b = good;
  b[0] = 'X';
  refused(b, "bad magic");
  b = good;
  b[8] = 2;
  refused(b, "version 2");
  b = good;
  b[12] = 0;
  b[13] = 0x20;  // width 8192
  refused(b, "dimensions out of range");
  b = good;
  b[100] ^= 0x40;
  refused(b, "CRC-32 mismatch");
  b = good;
  b.push_back(0);
  refused(b, "does not match its header");
  // A NaN with a correct CRC: caught by the table check.
  b = good;
  const float nan = std::nanf("");
  std::memcpy(&b[32 + 4], &nan, 4);
  const std::uint32_t crc = crc32(b.data(), b.size() - 4);
  for (int k = 0; k < 4; ++k) b[b.size() - 4 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
  refused(b, "not a finite number");
  CHECK_FALSE(load_distance_calibration("/nonexistent/dir/cal.rgcal", error).has_value());
  CHECK_THAT(error, Catch::Contains("cannot open"));
  std::remove(path.c_str());
}

TEST_CASE("calibration: the pipeline refuses a calibration of another size") {
  PipelineConfig pcfg;
  pcfg.calibration = std::make_shared<DistanceCalibration>(100, 100, 10, 8, 3);
  CHECK_THROWS_AS(Pipeline(CameraIntrinsics{}, pcfg), std::invalid_argument);
}

TEST_CASE("calibration: on the phantom it removes most of the intensity-related error") {
  SimCalibrationParams p;
  p.camera.width = p.camera.height = 100;
  p.camera.hfov_deg = 40.0;
  p.camera.raw_phase = true;
  p.camera.intensity_bias_mm = 30.0;
  p.frames_per_board = 25;
  std::string error;
  const auto cal = calibrate_on_phantom(p, error);
  INFO(error);
  REQUIRE(cal.has_value());
  CHECK(cal->layers() == 3);
  CHECK(cal->levels() == 8);
  for (const double d : {1100.0, 1300.0}) {
    const BoardErrorStats a = measure_board(p.camera, d, 0.5, 60, nullptr);
    const BoardErrorStats b = measure_board(p.camera, d, 0.5, 60, &*cal);
    std::printf(
        "test_tof: board %.0f mm: mean signed error %.2f -> %.2f mm, mean |bias| %.2f -> %.2f mm, plane RMS %.2f -> "
        "%.2f mm\n",
        d, a.mean_signed_error_mm, b.mean_signed_error_mm, a.mean_abs_bias_mm, b.mean_abs_bias_mm, a.plane_rms_mm,
        b.plane_rms_mm);
    CHECK(a.mean_abs_bias_mm > 5.0);  // the bias is there
    CHECK(b.mean_abs_bias_mm * 2.0 < a.mean_abs_bias_mm);
    CHECK(std::abs(b.mean_signed_error_mm) < 0.5);
    CHECK(b.plane_rms_mm * 2.0 < a.plane_rms_mm);
    CHECK(b.pixels > 9000);
  }
}

TEST_CASE("calibration: the calibrated pipeline finds the patient and process() allocates nothing") {
  SimCalibrationParams p;
  p.camera.raw_phase = true;
  p.camera.intensity_bias_mm = 30.0;
  p.frames_per_board = 6;
  std::string error;
  const auto cal = calibrate_on_phantom(p, error);
  INFO(error);
  REQUIRE(cal.has_value());
  PipelineConfig pcfg;
  pcfg.calibration = std::make_shared<DistanceCalibration>(*cal);
  PhantomConfig pc = p.camera;
  pc.realtime_pacing = false;
  SimPhantom ph(pc);
  Pipeline pipeline(ph.intrinsics(), pcfg);
  Frame f;
  f.resize(pc.width, pc.height);
  FrameResult r;
  Pipeline plain(ph.intrinsics(), PipelineConfig{});
  FrameResult r_plain;
  for (int k = 0; k < 5; ++k) {
    REQUIRE(ph.read(f, std::chrono::seconds(1)) == ReadStatus::kFrame);
    pipeline.process(f, true, 0, r);
    plain.process(f, true, 0, r_plain);
  }
  CHECK(plain.geometry().has_value());
  REQUIRE(pipeline.geometry().has_value());
#ifndef RESPGATE_TEST_SANITIZED
  REQUIRE(ph.read(f, std::chrono::seconds(1)) == ReadStatus::kFrame);
  t_allocations = 0;
  t_count_allocations = true;
  pipeline.process(f, true, 0, r);
  t_count_allocations = false;
  CHECK(t_allocations == 0);
#endif
}
