// The device clock mapping (drivers/usb/uvc_clock.hpp) against a simulated camera whose clock
// runs 50 ppm fast, whose payloads reach the host after a latency with jitter, and whose 32-bit
// counter wraps.
#include <cmath>
#include <cstdint>
#include <random>

#include <catch2/catch.hpp>

#include "drivers/usb/uvc_clock.hpp"

namespace respgate::uvc {
namespace {

constexpr std::uint32_t kClockHz = 30'000'000;
constexpr double kDeviceFastPpm = 50.0;
constexpr double kLatencyMinNs = 200'000;  // SCR sampled, then ~0.2-0.3 ms until the host has the payload
constexpr double kLatencyJitterNs = 100'000;
constexpr double kFramePeriodNs = 1e9 / 30;

// True time t (ns since the camera started) on the device counter.
struct SimulatedCamera {
  double start_ticks = 1000;
  [[nodiscard]] std::uint32_t ticks_at(double t_ns) const {
    const double ticks = start_ticks + t_ns * 1e-9 * kClockHz * (1 + kDeviceFastPpm * 1e-6);
    return static_cast<std::uint32_t>(static_cast<std::uint64_t>(std::llround(ticks)) & 0xFFFFFFFFu);
  }
};

// Feeds frames: at true time t the camera samples its SCR and sends; the host receives later.
// The host clock is true time + 5 s (another epoch).
struct Feeder {
  SimulatedCamera camera;
  UvcDeviceClock clock{kClockHz};
  std::mt19937_64 random{42};
  std::uniform_real_distribution<double> jitter{0.0, kLatencyJitterNs};
  double t_ns = 0;
  static constexpr double kHostEpochNs = 5e9;

  void frames(int n) {
    for (int i = 0; i < n; ++i) {
      t_ns += kFramePeriodNs;
      const double host = kHostEpochNs + t_ns + kLatencyMinNs + jitter(random);
      clock.add_sample(camera.ticks_at(t_ns), std::llround(host));
    }
  }
  // What the mapping can at best give for an event at true time t: t on the host clock plus the
  // mean latency (a host cannot see the constant part of the transfer latency).
  [[nodiscard]] double expected_host_ns(double t) const {
    return kHostEpochNs + t + kLatencyMinNs + kLatencyJitterNs / 2;
  }
};

TEST_CASE("no mapping until the window has its minimum of samples") {
  UvcDeviceClock clock(kClockHz);
  for (std::size_t i = 0; i + 1 < UvcDeviceClock::kMinSamples; ++i) {
    clock.add_sample(static_cast<std::uint32_t>(i * 1'000'000), static_cast<std::int64_t>(i) * 33'000'000);
    CHECK_FALSE(clock.to_host(0).valid);
  }
  clock.add_sample(9'000'000, 300'000'000);
  CHECK(clock.to_host(0).valid);
}

TEST_CASE("a device clock 50 ppm fast with latency jitter: drift, jitter and capture times recovered") {
  Feeder f;
  f.frames(600);  // 20 s at 30 fps: the window holds the last 256 frames (8.5 s)
  REQUIRE(f.clock.ready());
  // Stated bounds: drift within 5 ppm, jitter within 30 % of the simulated RMS (uniform 0..100 us:
  // 28.9 us), capture times within 20 us of the best a host can know.
  CHECK(std::abs(f.clock.device_drift_ppm() - kDeviceFastPpm) < 5.0);
  const double simulated_rms_ns = kLatencyJitterNs / std::sqrt(12.0);
  CHECK(std::abs(f.clock.jitter_rms_ns() - simulated_rms_ns) < 0.3 * simulated_rms_ns);
  // A frame's exposure began 10 ms before it was sent (its PTS).
  for (double back_ms : {10.0, 40.0, 200.0}) {
    const double t_exposure = f.t_ns - back_ms * 1e6;
    const UvcHostTime mapped = f.clock.to_host(f.camera.ticks_at(t_exposure));
    REQUIRE(mapped.valid);
    INFO("exposure " << back_ms << " ms before the newest sample");
    CHECK(std::abs(static_cast<double>(mapped.host_ns) - f.expected_host_ns(t_exposure)) < 20'000);
  }
}

TEST_CASE("the nominal frequency alone would be wrong by the drift: the fit is what corrects it") {
  // Sanity of the simulation: over 8.5 s, 50 ppm is 425 us, far beyond the 20 us bound above.
  Feeder f;
  f.frames(600);
  const double t_back = f.t_ns - 8.5e9;
  const UvcHostTime mapped = f.clock.to_host(f.camera.ticks_at(t_back));
  REQUIRE(mapped.valid);
  CHECK(std::abs(static_cast<double>(mapped.host_ns) - f.expected_host_ns(t_back)) < 20'000);
  const double nominal_error_ns = 8.5e9 * kDeviceFastPpm * 1e-6;
  CHECK(nominal_error_ns > 400'000);
}

TEST_CASE("the 32-bit device counter wraps without a jump in host time") {
  Feeder f;
  f.camera.start_ticks = 4294967296.0 - 3.0 * kClockHz;  // wraps 3 s into the stream
  f.frames(60);                                          // 2 s
  const double t_before = f.t_ns;
  const UvcHostTime before = f.clock.to_host(f.camera.ticks_at(t_before));
  f.frames(90);  // across the wrap
  const double t_after = f.t_ns;
  const UvcHostTime after = f.clock.to_host(f.camera.ticks_at(t_after));
  REQUIRE(before.valid);
  REQUIRE(after.valid);
  CHECK(f.camera.ticks_at(t_after) < f.camera.ticks_at(t_before));  // it did wrap
  CHECK(std::abs(static_cast<double>(after.host_ns - before.host_ns) - (t_after - t_before)) < 20'000);
  CHECK(f.clock.restarts() == 0);
  CHECK(std::abs(f.clock.device_drift_ppm() - kDeviceFastPpm) < 20.0);
}

TEST_CASE("a device clock that goes backwards is a restarted camera: the window starts again") {
  Feeder f;
  f.frames(100);
  f.camera.start_ticks = 0;  // the camera restarted; its counter is far below the last sample
  f.t_ns = 0;
  f.clock.add_sample(f.camera.ticks_at(1e6), 7'000'000'000);
  CHECK(f.clock.restarts() == 1);
  CHECK(f.clock.samples() == 1);
  CHECK_FALSE(f.clock.to_host(0).valid);
}

}  // namespace
}  // namespace respgate::uvc
