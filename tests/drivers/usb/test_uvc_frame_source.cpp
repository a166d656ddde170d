// The UVC frame source (drivers/usb/uvc_frame_source.hpp) on a fake transport that plays
// scripted payload streams on a thread of its own: which frames arrive with which pixels, seq and
// capture time, which are dropped and counted, and how it faults and comes back.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "core/tof/tof_decode.hpp"
#include "drivers/clock.hpp"
#include "drivers/usb/uvc_frame_source.hpp"

#include "tests/drivers/usb/fake_uvc_transport.hpp"
#include "tests/drivers/usb/uvc_payload_builder.hpp"
#include "tests/support/allocation_counter.hpp"

namespace respgate::uvc {
namespace {

using namespace std::chrono_literals;
using test::build_payload;
using test::FakeUvcTransport;
using test::PayloadSpec;

constexpr std::int64_t kFramePeriod_ns = 50'000'000;  // the 20 Hz of every stream here

UvcFrameSourceConfig config_for(UvcPixelLayout layout, std::uint32_t width = 8, std::uint32_t height = 4) {
  UvcFrameSourceConfig c;
  c.request.vendor_id = 0x1234;
  c.request.product_id = 0x5678;
  c.request.serial = "TEST01";
  c.request.format = {width, height, layout};
  c.request.frame_interval_100ns = 500'000;
  c.intrinsics = CameraIntrinsics::with_fov(static_cast<int>(width), static_cast<int>(height), 60.0);
  c.depth_unit_mm = 0.25f;
  return c;
}

UvcNegotiatedStream negotiated_for(const UvcFrameSourceConfig& c, std::uint32_t clock_frequency_hz = 0) {
  UvcNegotiatedStream n;
  n.format = c.request.format;
  n.frame_interval_100ns = c.request.frame_interval_100ns;
  n.max_payload_bytes = 1024;
  n.max_frame_bytes = static_cast<std::uint32_t>(c.request.format.frame_bytes());
  n.clock_frequency_hz = clock_frequency_hz;
  return n;
}

void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}

// A frame's bytes as a camera of this layout sends its depth and amplitude images.
std::vector<std::uint8_t> frame_bytes(UvcPixelLayout layout, const std::vector<std::uint16_t>& depth,
                                      const std::vector<std::uint16_t>& amplitude) {
  std::vector<std::uint8_t> out;
  switch (layout) {
    case UvcPixelLayout::kDepthZ16:
      for (std::uint16_t d : depth) put_u16(out, d);
      break;
    case UvcPixelLayout::kDepthThenAmplitudeY16:
      for (std::uint16_t d : depth) put_u16(out, d);
      for (std::uint16_t a : amplitude) put_u16(out, a);
      break;
    case UvcPixelLayout::kDepthAmplitudeInterleavedY16:
      for (std::size_t i = 0; i < depth.size(); ++i) {
        put_u16(out, depth[i]);
        put_u16(out, amplitude[i]);
      }
      break;
    case UvcPixelLayout::kRawCorrelationPlanes16: FAIL("not a depth layout"); break;
  }
  return out;
}

std::vector<std::uint8_t> raw_bytes(const RawPhaseFrame& raw) {
  std::vector<std::uint8_t> out;
  for (const auto& plane : raw.samples)
    for (std::uint16_t c : plane) put_u16(out, c);
  return out;
}

// Frame k's images: every pixel different, and different from frame to frame.
struct Images {
  std::vector<std::uint16_t> depth, amplitude;
};
Images images_of(int k, std::size_t pixels) {
  Images im;
  for (std::size_t i = 0; i < pixels; ++i) {
    im.depth.push_back(static_cast<std::uint16_t>(1000 + 100 * k + static_cast<int>(i)));
    im.amplitude.push_back(static_cast<std::uint16_t>(5000 + 100 * k + static_cast<int>(i)));
  }
  return im;
}

struct FrameOptions {
  std::size_t chunk = 40;                                   // image bytes a payload
  bool end_of_frame = true;                                 // EOF on the last payload
  std::size_t send_bytes = SIZE_MAX;                        // fewer: the frame is cut off there
  std::size_t extra_bytes = 0;                              // more than the format's, in the last payload
  std::optional<std::size_t> error_payload = std::nullopt;  // this payload has ERR set
  std::optional<std::uint32_t> pts = std::nullopt;
  std::optional<std::uint32_t> scr = std::nullopt;
  std::int64_t host_ns = 0;           // of the first payload (0: the fake stamps on delivery)
  std::chrono::nanoseconds delay{0};  // before the first payload
};

// Plays a camera on the fake: frames cut into payloads, FID toggling from frame to frame.
class ScriptedCamera {
 public:
  explicit ScriptedCamera(FakeUvcTransport& transport) : transport_(transport) {}

  void frame(std::vector<std::uint8_t> bytes, const FrameOptions& o = {}) {
    const std::size_t n = std::min(o.send_bytes, bytes.size());
    bytes.resize(n);
    bytes.insert(bytes.end(), o.extra_bytes, 0xee);
    std::size_t payload_index = 0;
    for (std::size_t at = 0; at < bytes.size(); at += o.chunk, ++payload_index) {
      const std::size_t len = std::min(o.chunk, bytes.size() - at);
      PayloadSpec spec;
      spec.frame_id = frame_id_;
      spec.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                       bytes.begin() + static_cast<std::ptrdiff_t>(at + len));
      spec.end_of_frame = o.end_of_frame && at + len == bytes.size();
      spec.error = o.error_payload == payload_index;
      spec.presentation_time_ticks = o.pts;
      if (o.scr) spec.source_clock = UvcSourceClock{*o.scr, 0};
      const std::int64_t host = o.host_ns != 0 ? o.host_ns + static_cast<std::int64_t>(payload_index) * 125'000 : 0;
      transport_.payload(build_payload(spec), host, payload_index == 0 ? o.delay : 0ns);
    }
    frame_id_ = !frame_id_;
  }
  // A header-only payload of the next frame: makes the previous one complete without EOF.
  void toggle() {
    PayloadSpec spec;
    spec.frame_id = frame_id_;
    transport_.payload(build_payload(spec));
  }

 private:
  FakeUvcTransport& transport_;
  bool frame_id_ = false;
};

Frame sized_frame(const UvcFrameSourceConfig& c) {
  Frame f;
  f.resize(c.intrinsics.width, c.intrinsics.height);
  return f;
}

struct Rig {
  explicit Rig(UvcPixelLayout layout, std::uint32_t clock_frequency_hz = 0)
      : Rig(config_for(layout), clock_frequency_hz) {}
  explicit Rig(const UvcFrameSourceConfig& c, std::uint32_t clock_frequency_hz = 0)
      : config(c), transport(negotiated_for(c, clock_frequency_hz)), source(transport, config), out(sized_frame(c)) {}
  [[nodiscard]] std::size_t pixels() const { return out.pixel_count(); }
  ReadStatus read(std::chrono::nanoseconds timeout = 2s) { return source.read(out, timeout); }

  UvcFrameSourceConfig config;
  FakeUvcTransport transport;
  UvcFrameSource source;
  ScriptedCamera camera{transport};
  Frame out;
};

std::int64_t elapsed_ns_since(std::int64_t start_ns) { return monotonic_ns() - start_ns; }

TEST_CASE("well-formed depth and amplitude frames (stacked planes) arrive with their pixels, in order, seq from 1") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  for (int k = 0; k < 3; ++k) {
    const Images im = images_of(k, rig.pixels());
    FrameOptions o;
    o.host_ns = 7'000'000'000 + k * kFramePeriod_ns;
    rig.camera.frame(frame_bytes(rig.config.request.format.layout, im.depth, im.amplitude), o);
  }
  for (int k = 0; k < 3; ++k) {
    REQUIRE(rig.read() == ReadStatus::kFrame);
    const Images im = images_of(k, rig.pixels());
    CHECK(rig.out.depth == im.depth);
    CHECK(rig.out.amplitude == im.amplitude);
    CHECK(rig.out.seq == static_cast<std::uint64_t>(k + 1));
    // No device clock: stamped with the first payload's receive time.
    CHECK(rig.out.capture_ns == 7'000'000'000 + k * kFramePeriod_ns);
    CHECK(rig.out.depth_unit_mm == 0.25f);
    CHECK(rig.out.truth_count == 0);
  }
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.frames_delivered == 3);
  CHECK(c.assembly.frames_completed == 3);
  CHECK(c.assembly.frames_dropped_total() == 0);
  CHECK(c.stamped_on_receipt == 3);
  CHECK(c.stamped_by_device_clock == 0);
  CHECK(c.ring_overruns == 0);
}

TEST_CASE("interleaved depth and amplitude are split per pixel") {
  Rig rig(UvcPixelLayout::kDepthAmplitudeInterleavedY16);
  const Images im = images_of(4, rig.pixels());
  rig.camera.frame(frame_bytes(rig.config.request.format.layout, im.depth, im.amplitude));
  REQUIRE(rig.read() == ReadStatus::kFrame);
  CHECK(rig.out.depth == im.depth);
  CHECK(rig.out.amplitude == im.amplitude);
}

TEST_CASE("a Z16 stream without amplitude gets the configured neutral amplitude at every pixel") {
  UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthZ16);
  SECTION("the default: the noise model's reference amplitude") {}
  SECTION("a value of the site's") { c.amplitude_without_y16 = 777; }
  Rig rig(c);
  const Images im = images_of(1, rig.pixels());
  rig.camera.frame(frame_bytes(UvcPixelLayout::kDepthZ16, im.depth, {}));
  REQUIRE(rig.read() == ReadStatus::kFrame);
  CHECK(rig.out.depth == im.depth);
  CHECK(std::all_of(rig.out.amplitude.begin(), rig.out.amplitude.end(),
                    [&](std::uint16_t a) { return a == c.amplitude_without_y16; }));
  CHECK(UvcFrameSourceConfig{}.amplitude_without_y16 == 3000);
}

TEST_CASE("raw correlation frames decode to what core decodes from the same samples, and keep their samples") {
  UvcFrameSourceConfig c = config_for(UvcPixelLayout::kRawCorrelationPlanes16);
  c.raw.modulation_hz = 20e6;
  c.raw.min_amplitude = 50.0;
  c.raw.saturation_level = 60000;
  Rig rig(c);
  const int w = c.intrinsics.width;
  const int h = c.intrinsics.height;
  std::vector<RawPhaseFrame> sent(2);
  for (int k = 0; k < 2; ++k) {
    RawPhaseFrame& raw = sent[static_cast<std::size_t>(k)];
    raw.resize(w, h);
    raw.modulation_hz = c.raw.modulation_hz;
    for (std::size_t i = 0; i < raw.pixel_count(); ++i) {
      const double distance_mm = 400.0 + 150.0 * static_cast<double>(i) + 10.0 * k;
      const double amplitude = i == 3 ? 20.0 : 900.0;  // pixel 3 below min_amplitude
      const TofSamples s = encode_pixel(distance_mm, amplitude, 1500.0, c.raw.modulation_hz);
      for (int p = 0; p < 4; ++p)
        raw.samples[static_cast<std::size_t>(p)][i] = static_cast<std::uint16_t>(std::lround(s.c[p]));
    }
    raw.samples[2][5] = 61000;  // pixel 5 saturated
    rig.camera.frame(raw_bytes(raw), {.chunk = 64});
  }
  TofDecodeParams params;
  params.saturation_level = c.raw.saturation_level;
  params.min_amplitude = c.raw.min_amplitude;
  params.depth_unit_mm = c.depth_unit_mm;
  for (int k = 0; k < 2; ++k) {
    REQUIRE(rig.read() == ReadStatus::kFrame);
    RawPhaseFrame expected_raw = sent[static_cast<std::size_t>(k)];
    expected_raw.seq = rig.out.seq;
    expected_raw.capture_ns = rig.out.capture_ns;
    Frame expected = sized_frame(c);
    REQUIRE(decode(expected_raw, params, expected));
    CHECK(rig.out.depth == expected.depth);
    CHECK(rig.out.amplitude == expected.amplitude);
    CHECK(rig.out.depth_unit_mm == c.depth_unit_mm);
    CHECK(rig.out.seq == static_cast<std::uint64_t>(k + 1));
    CHECK(rig.out.depth[3] == 0);
    CHECK(rig.out.depth[5] == 0);
    CHECK(rig.out.amplitude[5] == 0);
    // The decode is the distance that was encoded (up to the rounding of the samples).
    CHECK(rig.out.depth[0] * c.depth_unit_mm == Approx(400.0 + 10.0 * k).margin(2.0));
    CHECK(rig.out.depth[7] * c.depth_unit_mm == Approx(400.0 + 150.0 * 7 + 10.0 * k).margin(2.0));
    const RawPhaseFrame* kept = rig.source.last_raw_phase();
    REQUIRE(kept != nullptr);
    CHECK(kept->samples == sent[static_cast<std::size_t>(k)].samples);
    CHECK(kept->seq == rig.out.seq);
    CHECK(kept->capture_ns == rig.out.capture_ns);
    CHECK(kept->modulation_hz == c.raw.modulation_hz);
  }
}

std::vector<std::uint8_t> pattern_frame(const Rig& rig, int k) {
  const Images im = images_of(k, rig.pixels());
  return frame_bytes(rig.config.request.format.layout, im.depth, im.amplitude);
}

// The next read() brings frame k's images with this seq.
void check_next_frame(Rig& rig, int k, std::uint64_t seq) {
  REQUIRE(rig.read() == ReadStatus::kFrame);
  const Images im = images_of(k, rig.pixels());
  CHECK(rig.out.depth == im.depth);
  if (rig.config.request.format.layout != UvcPixelLayout::kDepthZ16) CHECK(rig.out.amplitude == im.amplitude);
  CHECK(rig.out.seq == seq);
}

// Everything scripted was played and no further frame is waiting.
void check_nothing_more(Rig& rig) {
  REQUIRE(rig.transport.wait_until_played(2000ms));
  CHECK(rig.read(20ms) == ReadStatus::kTimeout);
}

TEST_CASE("a frame whose FID toggles early is dropped as incomplete; the next is delivered, seq leaving a gap") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  rig.camera.frame(pattern_frame(rig, 0), {.end_of_frame = false, .send_bytes = 40});
  rig.camera.frame(pattern_frame(rig, 1));
  check_next_frame(rig, 1, 2);
  check_nothing_more(rig);
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.assembly.dropped(FrameDropReason::kIncomplete) == 1);
  CHECK(c.assembly.frames_dropped_total() == 1);
  CHECK(c.frames_delivered == 1);
}

TEST_CASE("a frame without end-of-frame is delivered when the next frame's FID toggles, not before") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  rig.camera.frame(pattern_frame(rig, 0), {.end_of_frame = false});
  check_nothing_more(rig);  // it may still grow: only the next frame's first payload ends it
  rig.camera.frame(pattern_frame(rig, 1), {.end_of_frame = false});
  check_next_frame(rig, 0, 1);
  rig.camera.toggle();
  check_next_frame(rig, 1, 2);
  CHECK(rig.source.counters().assembly.frames_dropped_total() == 0);
}

TEST_CASE("a payload with the error bit drops its frame, counted") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  rig.camera.frame(pattern_frame(rig, 0), {.error_payload = 1});
  rig.camera.frame(pattern_frame(rig, 1));
  check_next_frame(rig, 1, 2);
  check_nothing_more(rig);
  CHECK(rig.source.counters().assembly.dropped(FrameDropReason::kErrorBit) == 1);
}

TEST_CASE("short frames, truncated payloads and oversized payloads drop their frames, each counted") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  rig.camera.frame(pattern_frame(rig, 0), {.send_bytes = 100});  // EOF after 100 of 128 bytes
  rig.camera.frame(pattern_frame(rig, 1), {.end_of_frame = false, .send_bytes = 80});
  rig.transport.payload({12});                                  // one byte: not even a header; the frame has lost data
  rig.camera.frame(pattern_frame(rig, 2), {.extra_bytes = 2});  // the last payload overflows the frame
  rig.camera.frame(pattern_frame(rig, 3));
  check_next_frame(rig, 3, 4);
  check_nothing_more(rig);
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.assembly.dropped(FrameDropReason::kShort) == 1);
  CHECK(c.assembly.dropped(FrameDropReason::kInvalidPayload) == 1);
  CHECK(c.assembly.invalid(UvcPayloadStatus::kTruncatedHeader) == 1);
  CHECK(c.assembly.dropped(FrameDropReason::kOversized) == 1);
  CHECK(c.assembly.frames_dropped_total() == 3);
  CHECK(c.frames_delivered == 1);
}

TEST_CASE("a transport gap in the middle of a frame drops it; the next frame is delivered") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  rig.camera.frame(pattern_frame(rig, 0), {.end_of_frame = false, .send_bytes = 60});
  rig.transport.gap();
  rig.camera.frame(pattern_frame(rig, 1));
  check_next_frame(rig, 1, 2);
  check_nothing_more(rig);
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.assembly.dropped(FrameDropReason::kTransportGap) == 1);
  CHECK(c.assembly.transport_gaps == 1);
}

TEST_CASE("read() returns kTimeout when nothing arrives: after its timeout, not before, and soon after") {
  Rig rig(UvcPixelLayout::kDepthZ16);
  const std::int64_t start_ns = monotonic_ns();
  CHECK(rig.read(80ms) == ReadStatus::kTimeout);
  const std::int64_t took_ns = elapsed_ns_since(start_ns);
  CHECK(took_ns >= 80'000'000);
  CHECK(took_ns < 80'000'000 + kFramePeriod_ns);
  const std::int64_t zero_start_ns = monotonic_ns();
  CHECK(rig.read(0ns) == ReadStatus::kTimeout);
  CHECK(elapsed_ns_since(zero_start_ns) < kFramePeriod_ns);
}

TEST_CASE("read() wakes for a frame that arrives while it waits, without waiting out its timeout") {
  Rig rig(UvcPixelLayout::kDepthZ16);
  rig.camera.frame(pattern_frame(rig, 0), {.delay = 30ms});
  const std::int64_t start_ns = monotonic_ns();
  REQUIRE(rig.read(2s) == ReadStatus::kFrame);
  CHECK(elapsed_ns_since(start_ns) < 30'000'000 + kFramePeriod_ns);
}

TEST_CASE("a frame buffer of the wrong size is a fault, not a write past it") {
  Rig rig(UvcPixelLayout::kDepthZ16);
  Frame wrong;
  wrong.resize(4, 4);
  CHECK(rig.source.read(wrong, 10ms) == ReadStatus::kFault);
}

TEST_CASE(
    "a disconnect in the middle of a frame: that frame is never delivered, read() faults within a frame period "
    "and stays faulted; reopen() fails while the camera is away and brings the frames back when it returns") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  // Paced as a 20 Hz camera, stamped by the fake on delivery.
  for (int k = 0; k < 3; ++k) rig.camera.frame(pattern_frame(rig, k), {.delay = 50ms});
  rig.camera.frame(pattern_frame(rig, 3), {.end_of_frame = false, .send_bytes = 64, .delay = 50ms});
  rig.transport.disconnect(10ms);

  std::int64_t last_capture_ns = 0;
  for (int k = 0; k < 3; ++k) {
    check_next_frame(rig, k, static_cast<std::uint64_t>(k + 1));
    CHECK(rig.out.capture_ns > last_capture_ns);
    last_capture_ns = rig.out.capture_ns;
  }
  // The reader waits when the disconnect comes.
  REQUIRE(rig.read(2s) == ReadStatus::kFault);
  const std::int64_t fault_latency_ns = monotonic_ns() - rig.transport.disconnect_delivered_ns();
  REQUIRE(rig.transport.disconnect_delivered_ns() != 0);
  CHECK(fault_latency_ns < kFramePeriod_ns);
  std::printf("uvc frame source: kFault %.3f ms after the disconnect\n", static_cast<double>(fault_latency_ns) / 1e6);

  const std::int64_t again_ns = monotonic_ns();
  CHECK(rig.read(1s) == ReadStatus::kFault);  // at once, and again
  CHECK(elapsed_ns_since(again_ns) < kFramePeriod_ns);
  CHECK(rig.source.counters().assembly.dropped(FrameDropReason::kDisconnect) == 1);

  const std::int64_t reopen_ns = monotonic_ns();
  CHECK_FALSE(rig.source.reopen());
  CHECK(elapsed_ns_since(reopen_ns) < 100'000'000);
  CHECK(rig.source.last_open_error().find("no such device") != std::string::npos);
  CHECK(rig.source.last_open_error().find("1234:5678") != std::string::npos);
  CHECK(rig.read(10ms) == ReadStatus::kFault);  // still faulted

  rig.transport.attach();
  for (int k = 4; k < 7; ++k) rig.camera.frame(pattern_frame(rig, k), {.delay = 50ms});
  CHECK(rig.source.reopen());
  CHECK(rig.source.last_open_error().empty());
  std::uint64_t last_seq = 3;
  for (int k = 4; k < 7; ++k) {
    REQUIRE(rig.read() == ReadStatus::kFrame);
    const Images im = images_of(k, rig.pixels());
    CHECK(rig.out.depth == im.depth);
    CHECK(rig.out.seq > last_seq);  // the dropped frame 4 keeps its number: 5, 6, 7
    CHECK(rig.out.capture_ns > last_capture_ns);
    last_seq = rig.out.seq;
    last_capture_ns = rig.out.capture_ns;
  }
  CHECK(last_seq == 7);
  check_nothing_more(rig);
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.frames_delivered == 6);
  CHECK(c.reopens == 2);
  CHECK(c.reopen_failures == 1);
  CHECK(rig.transport.open_calls() == 3);
}

TEST_CASE("frames still in the ring when the camera goes are not delivered, and counted as abandoned at reopen()") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16);
  rig.camera.frame(pattern_frame(rig, 0));
  rig.camera.frame(pattern_frame(rig, 1));
  rig.transport.disconnect();
  REQUIRE(rig.transport.wait_until_played(2000ms));
  CHECK(rig.read(10ms) == ReadStatus::kFault);
  rig.transport.attach();
  rig.camera.frame(pattern_frame(rig, 2));
  REQUIRE(rig.source.reopen());
  check_next_frame(rig, 2, 3);
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.frames_abandoned == 2);
  CHECK(c.assembly.frames_completed == c.frames_delivered + c.ring_overruns + c.frames_abandoned);
}

TEST_CASE("reopen() returns false, quickly and with the transport's reason, while the camera cannot be opened") {
  Rig rig(UvcPixelLayout::kDepthZ16);
  rig.transport.fail_open(UvcTransportStatus::kAccessDenied, "udev rule missing for 1234:5678");
  for (int attempt = 0; attempt < 3; ++attempt) {
    const std::int64_t start_ns = monotonic_ns();
    CHECK_FALSE(rig.source.reopen());
    CHECK(elapsed_ns_since(start_ns) < 100'000'000);
  }
  CHECK(rig.source.last_open_error().find("access denied") != std::string::npos);
  CHECK(rig.source.last_open_error().find("udev rule missing") != std::string::npos);
  CHECK(rig.read(10ms) == ReadStatus::kFault);  // closed: no stream to wait for

  SECTION("a camera that comes back with another rate is refused") {
    rig.transport.fail_open(UvcTransportStatus::kOk);
    UvcNegotiatedStream faster = negotiated_for(rig.config);
    faster.frame_interval_100ns = 333'333;
    rig.transport.set_negotiated(faster);
    CHECK_FALSE(rig.source.reopen());
    CHECK(rig.source.last_open_error().find("30.00 Hz this time, 20.00 Hz") != std::string::npos);
    CHECK_FALSE(rig.transport.is_open());
    CHECK(rig.read(10ms) == ReadStatus::kFault);
  }
  SECTION("once it can be opened, frames flow again") {
    rig.transport.fail_open(UvcTransportStatus::kOk);
    rig.camera.frame(pattern_frame(rig, 2));
    REQUIRE(rig.source.reopen());
    check_next_frame(rig, 2, 1);
  }
  CHECK(rig.source.counters().reopen_failures >= 3);
}

// A device clock 40 ppm fast against its nominal 48 MHz, its counter about to wrap; each frame's
// exposure begins on the 20 Hz grid, its single payload leaves 30 ms later (readout) and arrives
// 0.2 ms after that (a fixed USB latency the host cannot see).
TEST_CASE("the PTS mapped through the SCR samples gives capture_ns on the host clock") {
  constexpr std::uint32_t kClock_hz = 48'000'000;
  constexpr double kDrift_ppm = 40.0;
  constexpr std::int64_t kStart_ns = 20'000'000'000;
  constexpr std::int64_t kReadout_ns = 30'000'000;
  constexpr std::int64_t kLatency_ns = 200'000;
  constexpr std::uint32_t kTicksAtStart = 0xffffffffu - 60'000'000u;  // wraps after 1.25 s
  const auto device_ticks = [&](std::int64_t host_ns) {
    const double ticks = static_cast<double>(host_ns - kStart_ns) * kClock_hz * (1.0 + kDrift_ppm * 1e-6) / 1e9;
    return static_cast<std::uint32_t>(kTicksAtStart + static_cast<std::uint64_t>(std::llround(ticks)));
  };
  Rig rig(UvcPixelLayout::kDepthZ16, kClock_hz);
  constexpr int kFrames = 60;  // 3 s: the counter wraps in the middle
  double worst_error_ns = 0;
  for (int k = 0; k < kFrames; ++k) {
    const std::int64_t exposure_ns = kStart_ns + k * kFramePeriod_ns;
    const std::int64_t sent_ns = exposure_ns + kReadout_ns;
    FrameOptions o;
    o.chunk = 64;  // one payload a frame: its SCR and receive time are one sample
    o.pts = device_ticks(exposure_ns);
    o.scr = device_ticks(sent_ns);
    o.host_ns = sent_ns + kLatency_ns;
    // One frame at a time: the fake plays as fast as it can, and the ring holds four.
    rig.camera.frame(pattern_frame(rig, k), o);
    REQUIRE(rig.read() == ReadStatus::kFrame);
    if (k < static_cast<int>(UvcDeviceClock::kMinSamples) - 1) {
      // Too few samples for the fit: the receive time of the first payload.
      CHECK(rig.out.capture_ns == exposure_ns + kReadout_ns + kLatency_ns);
    } else {
      // The best the host can know: exposure + the constant latency it cannot see.
      const double error_ns = std::abs(static_cast<double>(rig.out.capture_ns - (exposure_ns + kLatency_ns)));
      worst_error_ns = std::max(worst_error_ns, error_ns);
    }
  }
  CHECK(worst_error_ns < 1'000.0);
  std::printf("uvc frame source: PTS mapping, worst capture time error %.1f ns over %d frames\n", worst_error_ns,
              kFrames);
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.device_clock_ready);
  CHECK(c.device_drift_ppm == Approx(kDrift_ppm).margin(0.5));
  CHECK(c.stamped_on_receipt == UvcDeviceClock::kMinSamples - 1);
  CHECK(c.stamped_by_device_clock == kFrames - (UvcDeviceClock::kMinSamples - 1));
  CHECK(c.capture_times_clamped == 0);
}

TEST_CASE("capture_ns never goes backwards when the device clock takes over from receive times") {
  // Stamped on receipt, 1 ms apart, until the clock has its samples; then the PTS says each
  // exposure began 40 ms before its frame was sent: before the last receipt time.
  constexpr std::uint32_t kClock_hz = 1'000'000;  // a tick a microsecond
  Rig rig(UvcPixelLayout::kDepthZ16, kClock_hz);
  std::int64_t last_ns = 0;
  for (int k = 0; k < 12; ++k) {
    FrameOptions o;
    o.chunk = 64;
    o.scr = static_cast<std::uint32_t>(k * 1000);
    o.pts = static_cast<std::uint32_t>(k * 1000 - 40'000);  // wraps below 0, as the device counter does
    o.host_ns = 1'000'000'000 + k * 1'000'000;
    rig.camera.frame(pattern_frame(rig, k), o);
    REQUIRE(rig.read() == ReadStatus::kFrame);
    CHECK(rig.out.capture_ns > last_ns);
    last_ns = rig.out.capture_ns;
  }
  const UvcFrameSourceCounters c = rig.source.counters();
  CHECK(c.stamped_by_device_clock == 12 - (UvcDeviceClock::kMinSamples - 1));
  CHECK(c.capture_times_clamped == c.stamped_by_device_clock);
}

// The camera sends bursts of 8 frames, 4 ms apart, while the reader sleeps 3 ms after every
// frame: each burst overflows the ring, and reads overlap the writes of the next burst.
TEST_CASE("a slow reader: the newest frames are dropped and counted, and no delivered frame is torn") {
  UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthThenAmplitudeY16, 64, 48);
  Rig rig(c);
  constexpr int kFrames = 80;
  const std::size_t n = rig.pixels();
  for (int k = 0; k < kFrames; ++k) {
    // One value a frame in every pixel: a frame mixed from two would show two values.
    const std::vector<std::uint16_t> depth(n, static_cast<std::uint16_t>(1000 + k));
    const std::vector<std::uint16_t> amplitude(n, static_cast<std::uint16_t>(3000 + k));
    const auto delay = k % 8 == 0 ? std::chrono::nanoseconds(4ms) : std::chrono::nanoseconds(0);
    rig.camera.frame(frame_bytes(c.request.format.layout, depth, amplitude), {.chunk = 1024, .delay = delay});
  }
  std::uint64_t delivered = 0;
  std::uint64_t last_seq = 0;
  int torn = 0;
  while (rig.read(300ms) == ReadStatus::kFrame) {
    ++delivered;
    const std::uint16_t d = rig.out.depth[0];
    const std::uint16_t a = rig.out.amplitude[0];
    const bool whole =
        std::all_of(rig.out.depth.begin(), rig.out.depth.end(), [&](std::uint16_t v) { return v == d; }) &&
        std::all_of(rig.out.amplitude.begin(), rig.out.amplitude.end(), [&](std::uint16_t v) { return v == a; });
    if (!whole || a - d != 2000 || rig.out.seq != static_cast<std::uint64_t>(d - 1000 + 1)) ++torn;
    CHECK(rig.out.seq > last_seq);
    last_seq = rig.out.seq;
    std::this_thread::sleep_for(3ms);
  }
  CHECK(torn == 0);
  const UvcFrameSourceCounters counters = rig.source.counters();
  CHECK(counters.assembly.frames_completed == kFrames);
  CHECK(counters.ring_overruns > 0);
  CHECK(counters.frames_delivered == delivered);
  CHECK(counters.frames_delivered + counters.ring_overruns == kFrames);
  std::printf("uvc frame source: slow reader, %llu of %d frames delivered, %llu overruns\n",
              static_cast<unsigned long long>(delivered), kFrames,
              static_cast<unsigned long long>(counters.ring_overruns));
}

TEST_CASE("construction refuses what cannot work, naming the problem") {
  SECTION("intrinsics of another size than the requested stream") {
    UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthZ16);
    c.intrinsics = CameraIntrinsics::with_fov(10, 4, 60.0);
    FakeUvcTransport transport(negotiated_for(c));
    CHECK_THROWS_MATCHES(UvcFrameSource(transport, c), std::invalid_argument,
                         Catch::Matchers::Message("UvcFrameSource for UVC camera 1234:5678 serial \"TEST01\": the "
                                                  "intrinsics are for 10x4 pixels, the requested stream is 8x4"));
    CHECK(transport.open_calls() == 0);
  }
  SECTION("raw samples without a modulation frequency") {
    UvcFrameSourceConfig c = config_for(UvcPixelLayout::kRawCorrelationPlanes16);
    c.raw.modulation_hz = 0.0;
    FakeUvcTransport transport(negotiated_for(c));
    CHECK_THROWS_WITH(UvcFrameSource(transport, c), Catch::Matchers::Contains("positive modulation frequency"));
  }
  SECTION("a depth unit of 0") {
    UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthZ16);
    c.depth_unit_mm = 0.0f;
    FakeUvcTransport transport(negotiated_for(c));
    CHECK_THROWS_AS(UvcFrameSource(transport, c), std::invalid_argument);
  }
  SECTION("no camera attached") {
    const UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthZ16);
    FakeUvcTransport transport(negotiated_for(c));
    transport.detach();
    CHECK_THROWS_MATCHES(UvcFrameSource(transport, c), std::runtime_error,
                         Catch::Matchers::Message("UVC camera 1234:5678 serial \"TEST01\": open: no such device: "
                                                  "fake: no device 1234:5678 attached"));
  }
  SECTION("the camera agrees to another size") {
    const UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthZ16);
    UvcNegotiatedStream n = negotiated_for(c);
    n.format.width_px = 16;
    FakeUvcTransport transport(n);
    CHECK_THROWS_WITH(UvcFrameSource(transport, c),
                      Catch::Matchers::Contains("the camera agreed to 16x4 pixels, but the intrinsics are for 8x4"));
    CHECK_FALSE(transport.is_open());
  }
  SECTION("the camera's frames are smaller than the format's") {
    const UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthThenAmplitudeY16);
    UvcNegotiatedStream n = negotiated_for(c);
    n.max_frame_bytes = 64;
    FakeUvcTransport transport(n);
    CHECK_THROWS_WITH(UvcFrameSource(transport, c), Catch::Matchers::Contains("dwMaxVideoFrameSize"));
    CHECK_FALSE(transport.is_open());
  }
}

TEST_CASE("describe() names the camera, its serial, format, rate and clock") {
  Rig rig(UvcPixelLayout::kDepthThenAmplitudeY16, 48'000'000);
  CHECK(rig.source.describe() ==
        "UVC camera 1234:5678 serial \"TEST01\", 8x4 Z16 depth + Y16 amplitude planes, 20.00 Hz, device clock 48.000 "
        "MHz, isochronous, depth unit 0.25 mm");
  CHECK(rig.source.frame_rate_hz() == Approx(20.0));
  CHECK(rig.source.depth_unit_mm() == 0.25f);
  CHECK(rig.source.truth_channels().empty());
  Rig raw(UvcPixelLayout::kRawCorrelationPlanes16);
  CHECK(raw.source.describe().find("raw correlation c0..c3 planes (16-bit)") != std::string::npos);
  CHECK(raw.source.describe().find("decoded on the host at 20.000 MHz modulation") != std::string::npos);
  CHECK(raw.source.describe().find("no device clock") != std::string::npos);
}

TEST_CASE("the source owns a transport handed to it, and stops and closes it when it goes") {
  const UvcFrameSourceConfig c = config_for(UvcPixelLayout::kDepthZ16);
  auto owned = std::make_unique<FakeUvcTransport>(negotiated_for(c));
  FakeUvcTransport& transport = *owned;
  {
    UvcFrameSource source(std::move(owned), c);
    CHECK(transport.is_open());
    CHECK(transport.start_calls() == 1);
    ScriptedCamera camera(transport);
    const Images im = images_of(0, 32);
    camera.frame(frame_bytes(UvcPixelLayout::kDepthZ16, im.depth, {}));
    Frame out = sized_frame(c);
    REQUIRE(source.read(out, 2s) == ReadStatus::kFrame);
    CHECK(out.depth == im.depth);
  }
  // (the transport went with the source)
}

// The transport's thread is the fake's; here the test's own thread plays it (the fake, with
// nothing scripted, never calls the listener), so that the allocation counter sees the payload
// path and read() alike.
TEST_CASE("neither the payload path nor read() allocates") {
#ifdef RESPGATE_TEST_SANITIZED
  WARN("allocation counting is off under sanitizers");
#else
  for (const UvcPixelLayout layout :
       {UvcPixelLayout::kDepthThenAmplitudeY16, UvcPixelLayout::kDepthZ16,
        UvcPixelLayout::kDepthAmplitudeInterleavedY16, UvcPixelLayout::kRawCorrelationPlanes16}) {
    const UvcFrameSourceConfig c = config_for(layout);
    Rig rig(c, 1'000'000);
    std::vector<std::vector<std::uint8_t>> payloads;
    const std::size_t bytes = c.request.format.frame_bytes();
    for (int k = 0; k < 12; ++k) {
      for (std::size_t at = 0; at < bytes; at += 32) {
        PayloadSpec spec;
        spec.frame_id = k % 2 == 1;
        spec.data = test::counting_bytes(std::min<std::size_t>(32, bytes - at), at);
        spec.end_of_frame = at + 32 >= bytes;
        spec.presentation_time_ticks = static_cast<std::uint32_t>(k * 50'000);
        spec.source_clock = UvcSourceClock{static_cast<std::uint32_t>(k * 50'000 + 30'000), 0};
        payloads.push_back(build_payload(spec));
      }
    }
    const std::vector<std::uint8_t> truncated{1};
    t_allocations = 0;
    t_count_allocations = true;
    int frames = 0;
    for (std::size_t i = 0; i < payloads.size(); ++i) {
      rig.source.on_payload(payloads[i], 1'000'000'000 + static_cast<std::int64_t>(i) * 1'000'000);
      if (rig.source.read(rig.out, 0ns) == ReadStatus::kFrame) ++frames;
    }
    rig.source.on_payload(truncated, 2'000'000'000);
    rig.source.on_transport_gap();
    rig.source.on_disconnect();
    const ReadStatus after_disconnect = rig.source.read(rig.out, 0ns);
    t_count_allocations = false;
    CHECK(frames == 12);
    CHECK(after_disconnect == ReadStatus::kFault);
    CHECK(t_allocations == 0);
    CHECK(rig.source.counters().device_clock_ready);
  }
#endif
}

}  // namespace
}  // namespace respgate::uvc
