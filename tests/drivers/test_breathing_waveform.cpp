// The phantom's breathing waveform input: playback (the truth follows the waveform), the
// synthetic generator's shapes, resampling and the trace file readers.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "drivers/sim/breathing_trace_file.hpp"
#include "drivers/sim/breathing_waveform.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "drivers/sim/synthetic_breathing.hpp"

namespace respgate {
namespace {

using namespace std::chrono_literals;

// A small, fast phantom: the truth does not depend on the image size.
PhantomConfig small_config() {
  PhantomConfig c;
  c.realtime_pacing = false;
  c.width = 32;
  c.height = 32;
  return c;
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto path =
      std::filesystem::temp_directory_path() / ("respgate-test-waveform-" + std::to_string(getpid()) + "-" + name);
  std::ofstream(path) << text;
  return path;
}

double share_of(const BreathingWaveform& w, double lo, double hi) {
  const auto n = std::count_if(w.rise.begin(), w.rise.end(), [&](double r) { return r >= lo && r <= hi; });
  return static_cast<double>(n) / static_cast<double>(w.rise.size());
}

}  // namespace

TEST_CASE("the phantom plays a waveform: its truth follows it") {
  auto w = std::make_shared<BreathingWaveform>();
  w->sample_period_s = 0.1;
  for (int k = 0; k <= 40; ++k) w->rise.push_back(0.5 + 0.5 * std::sin(0.7 * k));  // 4 s, irregular enough
  PhantomConfig c = small_config();
  c.waveform = w;
  c.thorax_amplitude_mm = 2.0;
  c.abdomen_amplitude_mm = 6.0;
  c.abdomen_lag_s = 0.3;
  SimPhantom phantom(c);
  Frame f;
  f.resize(c.width, c.height);
  for (int k = 0; k < 100; ++k) {  // 5 s at 20 Hz: past the waveform's end, which holds
    REQUIRE(phantom.read(f, 10ms) == ReadStatus::kFrame);
    const double t_s = static_cast<double>(f.seq) / c.frame_rate_hz;
    REQUIRE(f.truth_count == 5);
    CHECK(f.truth[0] == Approx(2.0 * w->at(t_s)).margin(1e-4));
    CHECK(f.truth[1] == Approx(6.0 * w->at(t_s - 0.3)).margin(1e-4));
    CHECK(std::isnan(f.truth[4]));
  }
  CHECK(f.truth[1] == Approx(6.0 * w->rise.back()).margin(1e-4));
}

TEST_CASE("the default phantom is unchanged by the waveform option: no waveform, built-in cycles") {
  PhantomConfig c = small_config();
  SimPhantom phantom(c);
  Frame f;
  f.resize(c.width, c.height);
  REQUIRE(phantom.read(f, 10ms) == ReadStatus::kFrame);
  CHECK_FALSE(std::isnan(f.truth[4]));
}

TEST_CASE("the phantom rejects an unusable waveform, naming it") {
  PhantomConfig c = small_config();
  auto w = std::make_shared<BreathingWaveform>();
  c.waveform = w;
  CHECK_THROWS_WITH(SimPhantom(c), Catch::Contains("waveform: no samples"));
  w->rise = {0.0, -1.0};
  CHECK_THROWS_WITH(SimPhantom(c), Catch::Contains(">= 0"));
  w->rise = {0.0, 200.0};
  CHECK_THROWS_WITH(SimPhantom(c), Catch::Contains("exceeds 150 mm"));
}

TEST_CASE("waveform playback interpolates linearly and holds at both ends") {
  BreathingWaveform w;
  w.sample_period_s = 0.5;
  w.rise = {1.0, 3.0, 2.0};
  CHECK(w.at(-1.0) == 1.0);
  CHECK(w.at(0.25) == Approx(2.0));
  CHECK(w.at(0.75) == Approx(2.5));
  CHECK(w.at(5.0) == 2.0);
  CHECK(w.duration_s() == Approx(1.0));
  CHECK(w.max_rise() == 3.0);
}

TEST_CASE("resampling interpolates onto the grid and puts the minimum at 0") {
  const BreathingWaveform w = resample_waveform({10.0, 10.3, 11.0}, {5.0, 8.0, 1.0}, 0.1);
  REQUIRE(w.rise.size() == 11);
  CHECK(w.rise[0] == Approx(4.0));  // 5 - min 1
  CHECK(w.rise[1] == Approx(5.0));  // 6 - 1
  CHECK(w.rise[3] == Approx(7.0));  // the sample at 10.3
  CHECK(w.rise[10] == Approx(0.0).margin(1e-9));
  CHECK_THROWS_WITH(resample_waveform({0.0, 0.0}, {1.0, 2.0}, 0.1), Catch::Contains("do not increase"));
  CHECK_THROWS_WITH(resample_waveform({0.0}, {1.0}, 0.1), Catch::Contains("fewer than two"));
}

TEST_CASE("synthetic breathing: the dwell at end-exhale or end-inhale, amplitude, rate, seeds") {
  SyntheticBreathing p;
  p.amplitude_mm = 10.0;
  p.rate_bpm = 12.0;
  p.variation = 0.0;
  p.duration_s = 60.0;
  const BreathingWaveform exhale = synthetic_waveform(p);
  p.dwell = BreathingDwell::kEndInhale;
  const BreathingWaveform inhale = synthetic_waveform(p);
  CHECK(exhale.max_rise() == Approx(10.0));
  CHECK(inhale.max_rise() == Approx(10.0));
  CHECK(share_of(exhale, 0.0, 2.0) > 0.4);  // cos^4 lingers near full exhale (0.47)
  CHECK(share_of(exhale, 8.0, 10.0) < 0.25);
  CHECK(share_of(inhale, 8.0, 10.0) > 0.4);  // its mirror near full inhale
  CHECK(share_of(inhale, 0.0, 2.0) < 0.25);
  CHECK(exhale.at(0.0) == Approx(10.0));              // phase 0 = end of inhale
  CHECK(exhale.at(2.5) == Approx(0.0).margin(1e-9));  // half of the 5 s period
  CHECK(exhale.at(5.0) == Approx(10.0));

  p.variation = 0.08;
  p.seed = 3;
  const BreathingWaveform a = synthetic_waveform(p), b = synthetic_waveform(p);
  CHECK(a.rise == b.rise);
  p.seed = 4;
  CHECK(synthetic_waveform(p).rise != a.rise);
  CHECK(a.max_rise() > 10.0 * 0.8);
  CHECK(a.max_rise() <= 10.0 * 1.2 + 1e-9);  // 2.5 sigma at 8 %

  p.rate_bpm = 0.5;
  CHECK_THROWS_WITH(synthetic_waveform(p), Catch::Contains("rate_bpm"));
}

TEST_CASE("an external-marker CSV becomes a waveform of its most moving axis, exhale down") {
  std::string csv = "\"Frame\";\"Timestamp\";\"x\";\"y\";\"z\"\n";
  // z breathes (up 4 mm for 1 s of each 4 s: a dwell at the low end), x and y barely move.
  for (int k = 0; k < 80; ++k) {
    const double t_ms = 100.0 * k;
    const bool inhaled = (k % 40) < 10;
    const double z = 60.0 - (inhaled ? 4.0 : 0.0);  // this axis points away: inhale is -z
    char row[128];
    std::snprintf(row, sizeof row, "%d;%.0f;-490,%d;4,1;%.1f\n", k, t_ms, k % 2, z);
    std::string r = row;
    std::replace(r.begin() + r.find_last_of(';'), r.end(), '.', ',');
    csv += r;
  }
  csv += "0;0;0;0;0\n";  // a stray last row, as some files have
  const auto path = temp_file("marker.csv", csv);
  const BreathingWaveform w = read_breathing_trace(path, 0.1);
  std::filesystem::remove(path);
  REQUIRE(w.rise.size() == 80);
  CHECK(w.rise[0] == Approx(4.0));   // inhaled: up
  CHECK(w.rise[20] == Approx(0.0));  // exhale dwell: 0
}

TEST_CASE("the marker axis chosen is the one that breathes, not the one that drifts") {
  std::string csv = "\"Frame\";\"Timestamp\";\"x\";\"y\";\"z\"\n";
  for (int k = 0; k < 600; ++k) {  // 60 s at 10 Hz: x drifts by 30 mm, z breathes by 4 mm
    const double x = -490.0 + 0.05 * k;
    const double z = 60.0 + ((k % 40) < 10 ? 4.0 : 0.0);
    csv +=
        std::to_string(k) + ";" + std::to_string(100 * k) + ";" + std::to_string(x) + ";0;" + std::to_string(z) + "\n";
  }
  const auto path = temp_file("drift.csv", csv);
  const BreathingWaveform w = read_breathing_trace(path, 0.1);
  std::filesystem::remove(path);
  CHECK(w.max_rise() == Approx(4.0));  // x would have given 30 mm
  CHECK(w.rise[5] == Approx(4.0));
  CHECK(w.rise[20] == Approx(0.0));
}

TEST_CASE("a VXP trace becomes a waveform in mm") {
  std::string vxp = "[Header]\r\nVersion=1.6\r\n[Data]\r\n";
  for (int k = 0; k < 50; ++k) {
    const double cm = (k % 25) < 5 ? 0.5 : 0.1;
    vxp += std::to_string(cm) + ",0," + std::to_string(1000 + 40 * k) + ",0,1,,0\r\n";
  }
  const auto path = temp_file("trace.vxp", vxp);
  const BreathingWaveform w = read_breathing_trace(path, 0.04);
  std::filesystem::remove(path);
  REQUIRE(w.rise.size() == 50);
  CHECK(w.rise[0] == Approx(4.0));  // 0.4 cm above the exhale level
  CHECK(w.rise[10] == Approx(0.0));
}

TEST_CASE("a bad trace file is refused with its name and the problem") {
  const auto path = temp_file("bad.csv", "\"Frame\";\"Timestamp\";\"x\";\"y\";\"z\"\n0;0;a;b;c\n");
  CHECK_THROWS_WITH(read_breathing_trace(path), Catch::Contains("bad.csv") && Catch::Contains("not a number"));
  std::filesystem::remove(path);
  CHECK_THROWS_WITH(read_breathing_trace("/nonexistent/x.vxp"), Catch::Contains("cannot open"));
  const auto other = temp_file("trace.txt", "1\n");
  CHECK_THROWS_WITH(read_breathing_trace(other), Catch::Contains("unknown extension"));
  std::filesystem::remove(other);
}

}  // namespace respgate
