// The UVC frame assembler (drivers/usb/uvc_frame_assembler.hpp): which payload sequences make a
// frame, which are dropped, and that every drop is counted once under its reason.
#include <cstdint>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/usb/uvc_frame_assembler.hpp"

#include "tests/drivers/usb/uvc_payload_builder.hpp"
#include "tests/support/allocation_counter.hpp"

namespace respgate::uvc {
namespace {

using test::build_payload;
using test::counting_bytes;
using test::PayloadSpec;

// A small Z16 frame: 8 x 4 pixels, 64 bytes.
constexpr UvcFrameFormat kFormat{8, 4, UvcPixelLayout::kDepthZ16};
constexpr std::size_t kFrameBytes = 64;

struct ReceivedFrame {
  std::vector<std::uint8_t> bytes;
  AssembledFrame meta;
};

class CollectingSink final : public AssembledFrameSink {
 public:
  void on_frame(const AssembledFrame& frame) override {
    frames.push_back({std::vector<std::uint8_t>(frame.bytes.begin(), frame.bytes.end()), frame});
  }
  std::vector<ReceivedFrame> frames;
};

// Plays a camera: a frame's bytes cut into payloads, with the current FID, and a host clock.
class FakeCamera {
 public:
  explicit FakeCamera(UvcFrameAssembler& assembler) : assembler_(assembler) {}

  UvcPayloadStatus send(PayloadSpec spec) {
    spec.frame_id = frame_id_;
    host_ns_ += 125'000;  // one USB microframe
    return assembler_.on_payload(std::span<const std::uint8_t>(build_payload(spec)), host_ns_);
  }
  // The frame's bytes (counting from first_byte) in payloads of chunk bytes, EOF on the last.
  void send_frame(std::size_t frame_bytes, std::size_t chunk, bool end_of_frame = true, std::size_t first_byte = 0,
                  std::uint32_t pts = 0) {
    const auto bytes = counting_bytes(frame_bytes, first_byte);
    for (std::size_t at = 0; at < frame_bytes; at += chunk) {
      PayloadSpec spec;
      const std::size_t n = std::min(chunk, frame_bytes - at);
      spec.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                       bytes.begin() + static_cast<std::ptrdiff_t>(at + n));
      spec.end_of_frame = end_of_frame && at + n == frame_bytes;
      spec.presentation_time_ticks = pts;
      spec.source_clock = UvcSourceClock{pts + static_cast<std::uint32_t>(at), 7};
      send(spec);
    }
    next_frame();
  }
  void next_frame() { frame_id_ = !frame_id_; }
  [[nodiscard]] std::int64_t host_ns() const { return host_ns_; }

 private:
  UvcFrameAssembler& assembler_;
  bool frame_id_ = false;
  std::int64_t host_ns_ = 1'000'000'000;
};

PayloadSpec data_payload(std::size_t n, bool end_of_frame = false, std::size_t first_byte = 0) {
  PayloadSpec spec;
  spec.data = counting_bytes(n, first_byte);
  spec.end_of_frame = end_of_frame;
  return spec;
}

void check_counters_consistent(const UvcFrameAssembler& a) {
  const UvcAssemblyCounters& c = a.counters();
  CHECK(c.frames_begun == c.frames_completed + c.frames_dropped_total() + (a.frame_in_progress() ? 1 : 0));
}

struct Fixture {
  CollectingSink sink;
  UvcFrameAssembler assembler{kFormat, sink};
  FakeCamera camera{assembler};
};

TEST_CASE("the frame format's byte count follows its layout") {
  CHECK(kFormat.frame_bytes() == kFrameBytes);
  CHECK((UvcFrameFormat{640, 480, UvcPixelLayout::kDepthThenAmplitudeY16}.frame_bytes()) == 640u * 480 * 4);
  CHECK((UvcFrameFormat{640, 480, UvcPixelLayout::kDepthAmplitudeInterleavedY16}.frame_bytes()) == 640u * 480 * 4);
  CHECK((UvcFrameFormat{320, 240, UvcPixelLayout::kRawCorrelationPlanes16}.frame_bytes()) == 320u * 240 * 4 * 2);
}

TEST_CASE("well-formed frames in several payloads, FID toggling per frame, are assembled byte for byte") {
  Fixture f;
  for (std::uint32_t i = 0; i < 5; ++i) f.camera.send_frame(kFrameBytes, 20, true, i * 3, 1000 * (i + 1));
  REQUIRE(f.sink.frames.size() == 5);
  for (std::uint32_t i = 0; i < 5; ++i) {
    const ReceivedFrame& fr = f.sink.frames[i];
    CHECK(fr.bytes == counting_bytes(kFrameBytes, i * 3));
    CHECK(fr.meta.sequence == i);
    CHECK(fr.meta.frame_id == (i % 2 == 1));
    CHECK(fr.meta.ended_by_end_of_frame);
    CHECK(fr.meta.has_presentation_time);
    CHECK(fr.meta.presentation_time_ticks == 1000 * (i + 1));
    // The last SCR of the frame (its 4th payload began at byte 60), stamped with that payload's arrival.
    CHECK(fr.meta.source_clock.source_time_clock_ticks == 1000 * (i + 1) + 60);
    CHECK(fr.meta.source_clock_host_ns == fr.meta.last_payload_host_ns);
    CHECK(fr.meta.last_payload_host_ns - fr.meta.first_payload_host_ns == 3 * 125'000);
  }
  CHECK(f.assembler.counters().frames_completed == 5);
  CHECK(f.assembler.counters().frames_dropped_total() == 0);
  check_counters_consistent(f.assembler);
}

TEST_CASE("a single payload holding the whole frame is a frame") {
  Fixture f;
  f.camera.send_frame(kFrameBytes, kFrameBytes);
  f.camera.send_frame(kFrameBytes, kFrameBytes);
  CHECK(f.sink.frames.size() == 2);
}

TEST_CASE("the PTS of a frame is its first payload's") {
  Fixture f;
  PayloadSpec first = data_payload(32);
  first.presentation_time_ticks = 111;
  PayloadSpec second = data_payload(32, true, 32);
  second.presentation_time_ticks = 222;
  f.camera.send(first);
  f.camera.send(second);
  REQUIRE(f.sink.frames.size() == 1);
  CHECK(f.sink.frames[0].meta.presentation_time_ticks == 111);
}

TEST_CASE("a frame id that toggles early: the incomplete frame is dropped, the next one is assembled") {
  Fixture f;
  f.camera.send(data_payload(40));
  f.camera.next_frame();  // the camera begins the next frame 24 bytes early
  f.camera.send_frame(kFrameBytes, 16);
  REQUIRE(f.sink.frames.size() == 1);
  CHECK(f.sink.frames[0].bytes == counting_bytes(kFrameBytes));
  CHECK(f.assembler.counters().dropped(FrameDropReason::kIncomplete) == 1);
  CHECK(f.assembler.counters().frames_dropped_total() == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("without EOF, a frame with exactly its bytes is completed by the next frame's FID toggle") {
  Fixture f;
  f.camera.send_frame(kFrameBytes, 32, /*end_of_frame=*/false);
  CHECK(f.sink.frames.empty());  // not yet: more bytes of this frame could still come
  f.camera.send_frame(kFrameBytes, 32, false, 5);
  REQUIRE(f.sink.frames.size() == 1);
  CHECK(f.sink.frames[0].bytes == counting_bytes(kFrameBytes));
  CHECK_FALSE(f.sink.frames[0].meta.ended_by_end_of_frame);
  f.camera.send(data_payload(0));  // the third frame's first payload completes the second
  REQUIRE(f.sink.frames.size() == 2);
  CHECK(f.sink.frames[1].bytes == counting_bytes(kFrameBytes, 5));
  check_counters_consistent(f.assembler);
}

TEST_CASE("without EOF, a frame with fewer bytes is dropped at the FID toggle as incomplete") {
  Fixture f;
  f.camera.send_frame(kFrameBytes - 2, 31, false);
  f.camera.send_frame(kFrameBytes, 32);
  REQUIRE(f.sink.frames.size() == 1);
  CHECK(f.assembler.counters().dropped(FrameDropReason::kIncomplete) == 1);
}

TEST_CASE("EOF with fewer bytes than the format: the frame is dropped as short") {
  Fixture f;
  f.camera.send_frame(kFrameBytes - 1, 21);
  CHECK(f.sink.frames.empty());
  CHECK(f.assembler.counters().dropped(FrameDropReason::kShort) == 1);
  f.camera.send_frame(kFrameBytes, 21);
  CHECK(f.sink.frames.size() == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("more bytes than the format: the frame is dropped as oversized, the rest of it skipped") {
  Fixture f;
  f.camera.send(data_payload(60));
  f.camera.send(data_payload(8));  // 68 > 64: not written
  f.camera.send(data_payload(8, true));
  CHECK(f.sink.frames.empty());
  CHECK(f.assembler.counters().dropped(FrameDropReason::kOversized) == 1);
  CHECK(f.assembler.counters().payloads_discarded == 1);
  f.camera.next_frame();
  f.camera.send_frame(kFrameBytes, 64);
  CHECK(f.sink.frames.size() == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("a single payload larger than the whole frame is dropped, nothing written beyond the buffer") {
  Fixture f;
  f.camera.send(data_payload(kFrameBytes + 1, true));
  CHECK(f.sink.frames.empty());
  CHECK(f.assembler.counters().dropped(FrameDropReason::kOversized) == 1);
}

TEST_CASE("the error bit in any payload drops the frame as corrupt, and the next frame is assembled") {
  Fixture f;
  f.camera.send(data_payload(32));
  PayloadSpec bad = data_payload(16, false, 32);
  bad.error = true;
  f.camera.send(bad);
  f.camera.send(data_payload(16, true, 48));  // the rest of the corrupt frame: skipped
  CHECK(f.sink.frames.empty());
  CHECK(f.assembler.counters().dropped(FrameDropReason::kErrorBit) == 1);
  CHECK(f.assembler.counters().payloads_discarded == 1);
  f.camera.next_frame();
  f.camera.send_frame(kFrameBytes, 32);
  CHECK(f.sink.frames.size() == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("the error bit on a frame's first payload drops that frame") {
  Fixture f;
  PayloadSpec bad = data_payload(kFrameBytes, true);
  bad.error = true;
  f.camera.send(bad);
  CHECK(f.sink.frames.empty());
  CHECK(f.assembler.counters().dropped(FrameDropReason::kErrorBit) == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("empty payloads (header only) and empty transfers are valid and add no bytes") {
  Fixture f;
  f.camera.send(data_payload(0));
  f.camera.send(data_payload(32));
  REQUIRE(f.assembler.on_payload({}, f.camera.host_ns()) == UvcPayloadStatus::kEmptyTransfer);
  f.camera.send(data_payload(0));
  f.camera.send(data_payload(32, false, 32));
  f.camera.send(data_payload(0, true));  // EOF on a header-only payload
  REQUIRE(f.sink.frames.size() == 1);
  CHECK(f.sink.frames[0].bytes == counting_bytes(kFrameBytes));
  CHECK(f.assembler.counters().empty_transfers == 1);
  CHECK(f.assembler.counters().invalid_payloads_total() == 0);
}

TEST_CASE("a payload with a bad header during a frame drops the frame and is counted by its status") {
  Fixture f;
  const struct {
    const char* what;
    std::vector<std::uint8_t> bytes;
    UvcPayloadStatus status;
  } cases[] = {
      {"truncated", {0x02}, UvcPayloadStatus::kTruncatedHeader},
      {"length 0", {0x00, 0x80, 1, 2}, UvcPayloadStatus::kHeaderLengthTooSmall},
      {"length 1", {0x01, 0x80, 1, 2}, UvcPayloadStatus::kHeaderLengthTooSmall},
      {"beyond", {0x09, 0x80, 1, 2}, UvcPayloadStatus::kHeaderLengthBeyondPayload},
      {"PTS flag, 2-byte header", {0x02, 0x84, 1, 2, 3, 4}, UvcPayloadStatus::kHeaderTooShortForFields},
      {"no EOH", {0x02, 0x00, 1, 2}, UvcPayloadStatus::kEndOfHeaderMissing},
  };
  std::uint64_t dropped = 0;
  for (const auto& c : cases) {
    INFO(c.what);
    f.camera.send(data_payload(16));
    CHECK(f.assembler.on_payload(std::span<const std::uint8_t>(c.bytes), f.camera.host_ns()) == c.status);
    CHECK(f.assembler.counters().invalid(c.status) >= 1);
    CHECK(f.assembler.counters().dropped(FrameDropReason::kInvalidPayload) == ++dropped);
    f.camera.send(data_payload(48, true, 16));  // the frame's remaining bytes: skipped, not a frame
    CHECK(f.sink.frames.empty());
    f.camera.next_frame();
  }
  CHECK(f.assembler.counters().invalid_payloads_total() == std::size(cases));
  f.camera.send_frame(kFrameBytes, 16);
  CHECK(f.sink.frames.size() == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("a bad header between frames is counted but drops nothing") {
  Fixture f;
  const std::vector<std::uint8_t> bad{0x00, 0x80};
  f.assembler.on_payload(std::span<const std::uint8_t>(bad), 0);
  f.camera.send_frame(kFrameBytes, 32);
  CHECK(f.sink.frames.size() == 1);
  CHECK(f.assembler.counters().frames_dropped_total() == 0);
  CHECK(f.assembler.counters().invalid(UvcPayloadStatus::kHeaderLengthTooSmall) == 1);
}

TEST_CASE("a transport stall in the middle of a frame drops it; the frame after it is assembled") {
  Fixture f;
  f.camera.send(data_payload(32));
  f.assembler.on_transport_gap();
  CHECK_FALSE(f.assembler.frame_in_progress());
  f.camera.send(data_payload(32, true, 32));  // the late rest of the frame: skipped
  CHECK(f.sink.frames.empty());
  CHECK(f.assembler.counters().dropped(FrameDropReason::kTransportGap) == 1);
  CHECK(f.assembler.counters().frames_dropped_total() == 1);  // one lost frame, counted once
  f.camera.next_frame();
  f.camera.send_frame(kFrameBytes, 32);
  CHECK(f.sink.frames.size() == 1);
  CHECK(f.assembler.counters().transport_gaps == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("a transport stall between frames drops nothing") {
  Fixture f;
  f.camera.send_frame(kFrameBytes, 32);
  f.assembler.on_transport_gap();
  f.camera.send_frame(kFrameBytes, 32);
  CHECK(f.sink.frames.size() == 2);
  CHECK(f.assembler.counters().frames_dropped_total() == 0);
  CHECK(f.assembler.counters().transport_gaps == 1);
}

TEST_CASE("a disconnect in the middle of a frame drops it; after reconnecting, frames are assembled again") {
  Fixture f;
  f.camera.send_frame(kFrameBytes, 32);
  f.camera.send(data_payload(48));
  f.assembler.on_disconnect();
  CHECK(f.assembler.counters().dropped(FrameDropReason::kDisconnect) == 1);
  CHECK_FALSE(f.assembler.frame_in_progress());
  // The device comes back and its stream starts afresh, possibly with the same FID as before.
  f.camera.send_frame(kFrameBytes, 32, true, 9);
  REQUIRE(f.sink.frames.size() == 2);
  CHECK(f.sink.frames[1].bytes == counting_bytes(kFrameBytes, 9));
  CHECK(f.assembler.counters().disconnects == 1);
  check_counters_consistent(f.assembler);
}

TEST_CASE("still-image payloads are ignored and do not disturb the video frame") {
  Fixture f;
  f.camera.send(data_payload(32));
  PayloadSpec still = data_payload(100, true);
  still.still_image = true;
  f.camera.send(still);
  f.camera.send(data_payload(32, true, 32));
  REQUIRE(f.sink.frames.size() == 1);
  CHECK(f.sink.frames[0].bytes == counting_bytes(kFrameBytes));
  CHECK(f.assembler.counters().still_image_payloads_ignored == 1);
}

TEST_CASE("every drop reason has a message of its own") {
  for (std::size_t i = 0; i < kFrameDropReasonCount; ++i) {
    const std::string text = to_string(static_cast<FrameDropReason>(i));
    CHECK(text != "unknown drop reason");
    for (std::size_t j = 0; j < i; ++j) CHECK(text != to_string(static_cast<FrameDropReason>(j)));
  }
}

TEST_CASE("assembling frames allocates nothing per payload") {
  std::vector<std::vector<std::uint8_t>> payloads;
  for (int frame = 0; frame < 4; ++frame) {
    for (int part = 0; part < 4; ++part) {
      PayloadSpec spec = data_payload(16, part == 3, static_cast<std::size_t>(part) * 16);
      spec.frame_id = frame % 2 == 1;
      spec.presentation_time_ticks = 1;
      payloads.push_back(build_payload(spec));
    }
  }
  class CountingSink final : public AssembledFrameSink {
   public:
    void on_frame(const AssembledFrame& frame) override { bytes += frame.bytes.size(); }
    std::size_t bytes = 0;
  } counting;
  UvcFrameAssembler quiet(kFormat, counting);
  t_allocations = 0;
  t_count_allocations = true;
  for (const auto& p : payloads) quiet.on_payload(std::span<const std::uint8_t>(p), 0);
  t_count_allocations = false;
  CHECK(counting.bytes == 4 * kFrameBytes);
  CHECK(t_allocations == 0);
}

}  // namespace
}  // namespace respgate::uvc
