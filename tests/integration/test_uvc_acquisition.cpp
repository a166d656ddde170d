// respgated's acquisition loop on the UVC frame source over a fake transport (a camera that
// streams at 20 Hz, is unplugged in the middle of a frame and plugged back): the fault is seen
// within a frame period, the source is declared lost and reopened with backoff while the camera
// is away, and frames flow again on their own when it returns.
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <stop_token>
#include <thread>
#include <vector>

#include "daemon/respgated/acquisition_loop.hpp"
#include "drivers/clock.hpp"
#include "drivers/usb/uvc_frame_source.hpp"
#include "tests/drivers/usb/fake_uvc_transport.hpp"
#include "tests/drivers/usb/uvc_payload_builder.hpp"

using namespace respgate;
using namespace std::chrono_literals;

namespace {

constexpr std::uint32_t kWidth = 16, kHeight = 8;
constexpr std::int64_t kFramePeriod_ns = 50'000'000;

uvc::UvcFrameSourceConfig camera_config() {
  uvc::UvcFrameSourceConfig c;
  c.request.vendor_id = 0x1234;
  c.request.product_id = 0x5678;
  c.request.format = {kWidth, kHeight, uvc::UvcPixelLayout::kDepthZ16};
  c.request.frame_interval_100ns = 500'000;
  c.intrinsics = CameraIntrinsics::with_fov(kWidth, kHeight, 60.0);
  c.depth_unit_mm = 1.0f;
  return c;
}

uvc::UvcNegotiatedStream negotiated(const uvc::UvcFrameSourceConfig& c) {
  uvc::UvcNegotiatedStream n;
  n.format = c.request.format;
  n.frame_interval_100ns = c.request.frame_interval_100ns;
  n.max_payload_bytes = 4096;
  n.max_frame_bytes = static_cast<std::uint32_t>(c.request.format.frame_bytes());
  return n;
}

// Frames of the camera, one payload each, 50 ms apart; `partial` sends only half of the last.
class Camera {
 public:
  explicit Camera(uvc::test::FakeUvcTransport& transport) : transport_(transport) {}
  void frames(int count, bool partial_last = false) {
    for (int k = 0; k < count; ++k) {
      uvc::test::PayloadSpec spec;
      spec.frame_id = frame_id_;
      const bool cut = partial_last && k == count - 1;
      const std::size_t bytes = (cut ? kWidth * kHeight / 2 : kWidth * kHeight) * 2;
      spec.data.assign(bytes, 0x10);
      spec.end_of_frame = !cut;
      transport_.payload(uvc::test::build_payload(spec), 0, 50ms);
      frame_id_ = !frame_id_;
    }
  }

 private:
  uvc::test::FakeUvcTransport& transport_;
  bool frame_id_ = false;
};

// Polls an atomic condition (a test's observer, not the real-time path).
template <typename Condition>
std::int64_t wait_until(Condition condition, std::chrono::milliseconds timeout) {
  const std::int64_t start = monotonic_ns();
  while (!condition()) {
    if (monotonic_ns() - start > std::chrono::nanoseconds(timeout).count()) return -1;
    std::this_thread::sleep_for(1ms);
  }
  return monotonic_ns();
}

}  // namespace

TEST_CASE("acquisition on a UVC camera: an unplug faults within a frame period, the camera comes back on its own") {
  const uvc::UvcFrameSourceConfig config = camera_config();
  uvc::test::FakeUvcTransport transport(negotiated(config));
  uvc::UvcFrameSource source(transport, config);
  Camera camera(transport);
  DaemonFramePool pool(static_cast<int>(kWidth), static_cast<int>(kHeight));
  SharedState state;
  AcquisitionOptions options;
  options.read_timeout_ns = 100'000'000;
  options.lost_after_ns = 200'000'000;
  options.reopen_backoff_min_ns = 50'000'000;
  options.reopen_backoff_max_ns = 200'000'000;

  camera.frames(6, true);  // five whole frames, then the camera goes in the middle of the sixth
  transport.disconnect(10ms);
  std::jthread acquisition([&](std::stop_token stop) { run_acquisition(stop, source, pool, state, options); });
  // A consumer that frees the slots, as processing does.
  std::jthread consumer([&](std::stop_token stop) {
    while (!stop.stop_requested()) {
      DaemonFramePool::Index i = 0;
      if (pool.take_filled(i)) pool.release(i);
      std::this_thread::sleep_for(1ms);
    }
  });

  REQUIRE(wait_until([&] { return state.source_fault.load(); }, 3000ms) > 0);
  const std::int64_t fault_after_ns = monotonic_ns() - transport.disconnect_delivered_ns();
  std::printf("uvc acquisition: source_fault %.3f ms after the disconnect\n",
              static_cast<double>(fault_after_ns) / 1e6);
  CHECK(fault_after_ns < kFramePeriod_ns);
  CHECK(state.frames_received.load() == 5);  // the half frame was never delivered
  // Lost after lost_after without a frame; reopen attempts fail while it is away.
  REQUIRE(wait_until([&] { return state.source_lost.load(); }, 2000ms) > 0);
  REQUIRE(wait_until([&] { return state.source_reopen_failures.load() >= 2; }, 3000ms) > 0);
  CHECK(state.source_fault.load());
  CHECK(state.frames_received.load() == 5);

  // Plugged back: the next reopen succeeds and frames flow; the fault and the loss end.
  transport.attach();
  camera.frames(5);
  REQUIRE(wait_until([&] { return state.frames_received.load() >= 8; }, 3000ms) > 0);
  CHECK_FALSE(state.source_fault.load());
  CHECK_FALSE(state.source_lost.load());
  CHECK(state.source_reopens.load() > state.source_reopen_failures.load());
  acquisition.request_stop();
  consumer.request_stop();
}
