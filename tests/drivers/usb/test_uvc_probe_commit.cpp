// Stream negotiation (drivers/usb/uvc_probe_commit.hpp): the probe/commit block against the
// byte offsets of UVC 1.5 table 4-75, the choice of format, frame and interval on the real
// RealSense D421 and D555 descriptors (tests/drivers/usb/descriptors/), the probe/commit sequence
// against a fake camera's control pipe that accepts, moves the interval, changes the format,
// answers short, stalls the commit or announces too small a frame, and the alternate setting.
#include <cstdint>
#include <functional>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/usb/uvc_probe_commit.hpp"

#include "tests/drivers/usb/lsusb_descriptor_text.hpp"

namespace respgate::uvc {
namespace {

using Catch::Matchers::Contains;

// A block whose every field has a value of its own, each byte distinct, so that a field written
// at the wrong offset or with the wrong width shows.
UvcProbeCommitBlock distinct_block() {
  UvcProbeCommitBlock b;
  b.hint_bits = 0x0201;
  b.format_index = 0x03;
  b.frame_index = 0x04;
  b.frame_interval_100ns = 0x08070605;
  b.key_frame_rate = 0x0a09;
  b.p_frame_rate = 0x0c0b;
  b.compression_quality = 0x0e0d;
  b.compression_window_size = 0x100f;
  b.delay_ms = 0x1211;
  b.max_video_frame_bytes = 0x16151413;
  b.max_payload_transfer_bytes = 0x1a191817;
  b.clock_frequency_hz = 0x1e1d1c1b;
  b.framing_info_bits = 0x1f;
  b.preferred_version = 0x20;
  b.min_version = 0x21;
  b.max_version = 0x22;
  b.usage = 0x23;
  b.bit_depth_luma = 0x24;
  b.settings_bits = 0x25;
  b.max_reference_frames_plus1 = 0x26;
  b.rate_control_modes_bits = 0x2827;
  b.layout_per_stream_bits = 0x302f2e2d2c2b2a29;
  return b;
}

// The fields a shorter block does not carry, zeroed as decoding leaves them.
UvcProbeCommitBlock cut_to(UvcProbeCommitBlock b, std::size_t length) {
  if (length < kUvcProbeLength15Bytes) {
    b.usage = b.bit_depth_luma = b.settings_bits = b.max_reference_frames_plus1 = 0;
    b.rate_control_modes_bits = 0;
    b.layout_per_stream_bits = 0;
  }
  if (length < kUvcProbeLength11Bytes) {
    b.clock_frequency_hz = 0;
    b.framing_info_bits = b.preferred_version = b.min_version = b.max_version = 0;
  }
  return b;
}

TEST_CASE("probe/commit: the block's length follows bcdUVC") {
  CHECK(uvc_probe_commit_length_bytes(0x0100) == 26);
  CHECK(uvc_probe_commit_length_bytes(0x010a) == 26);
  CHECK(uvc_probe_commit_length_bytes(0x0110) == 34);
  CHECK(uvc_probe_commit_length_bytes(0x0140) == 34);
  CHECK(uvc_probe_commit_length_bytes(0x0150) == 48);
}

TEST_CASE("probe/commit: each field at the spec's byte offset, little endian") {
  std::vector<std::uint8_t> bytes(48, 0xee);
  REQUIRE(encode_uvc_probe_commit(distinct_block(), bytes));
  // distinct_block() puts byte value n + 1 at offset n: bmHint 0-1, bFormatIndex 2, bFrameIndex 3,
  // dwFrameInterval 4-7, wKeyFrameRate 8-9, wPFrameRate 10-11, wCompQuality 12-13,
  // wCompWindowSize 14-15, wDelay 16-17, dwMaxVideoFrameSize 18-21, dwMaxPayloadTransferSize
  // 22-25, dwClockFrequency 26-29, bmFramingInfo 30, bPreferedVersion 31, bMinVersion 32,
  // bMaxVersion 33, bUsage 34, bBitDepthLuma 35, bmSettings 36, bMaxNumberOfRefFramesPlus1 37,
  // bmRateControlModes 38-39, bmLayoutPerStream 40-47.
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    INFO("offset " << i);
    CHECK(bytes[i] == i + 1);
  }
}

TEST_CASE("probe/commit: encode and decode round trip for UVC 1.0, 1.1 and 1.5 lengths") {
  for (std::size_t length : {kUvcProbeLength10Bytes, kUvcProbeLength11Bytes, kUvcProbeLength15Bytes}) {
    INFO(length << " bytes");
    std::vector<std::uint8_t> bytes(length, 0);
    REQUIRE(encode_uvc_probe_commit(distinct_block(), bytes));
    for (std::size_t i = 0; i < length; ++i) CHECK(bytes[i] == i + 1);  // nothing past the version's fields
    UvcProbeCommitBlock decoded;
    REQUIRE(decode_uvc_probe_commit(bytes, decoded));
    CHECK(decoded == cut_to(distinct_block(), length));
  }
}

TEST_CASE("probe/commit: other lengths are refused, longer answers decoded as 1.5") {
  std::vector<std::uint8_t> bytes(27, 0);
  CHECK_FALSE(encode_uvc_probe_commit(distinct_block(), bytes));
  CHECK(bytes == std::vector<std::uint8_t>(27, 0));
  UvcProbeCommitBlock decoded = distinct_block();
  CHECK_FALSE(decode_uvc_probe_commit(std::vector<std::uint8_t>(25, 1), decoded));
  CHECK(decoded == distinct_block());  // untouched

  std::vector<std::uint8_t> long_answer(60, 0xff);
  REQUIRE(encode_uvc_probe_commit(distinct_block(), std::span(long_answer).first(48)));
  REQUIRE(decode_uvc_probe_commit(long_answer, decoded));
  CHECK(decoded == distinct_block());
  // 40 bytes: a 1.1 block and part of the 1.5 fields; those are not read.
  REQUIRE(decode_uvc_probe_commit(std::span(long_answer).first(40), decoded));
  CHECK(decoded == cut_to(distinct_block(), 40));
}

UvcStreamingInterface camera_interface(const char* dump) {
  const auto rebuilt = test::rebuild_configuration_from_lsusb(test::read_descriptor_dump(dump));
  const UvcDeviceDescriptors d = parse_uvc_descriptors(rebuilt.bytes);
  REQUIRE(d.ok());
  REQUIRE(d.streaming_interfaces.size() == 1);
  return d.streaming_interfaces[0];
}

UvcFrameFormat z16(std::uint32_t width_px, std::uint32_t height_px) {
  return UvcFrameFormat{width_px, height_px, UvcPixelLayout::kDepthZ16};
}

TEST_CASE("selection on the D421: format 1 (Z16), the frame's index, the nearest interval") {
  const UvcStreamingInterface s = camera_interface("realsense_d421_depth.lsusb.txt");
  UvcStreamSelection sel = select_uvc_stream(s, z16(848, 480), 333333);
  REQUIRE(sel.ok());
  CHECK(sel.format_index == 1);  // the Z16 format; format 2 has an unknown GUID
  CHECK(sel.frame_index == 7);   // 848x480 is the dump's bFrameIndex 7
  CHECK(sel.frame_interval_100ns == 333333);
  CHECK(sel.frame.width_px == 848);

  // 848x480 offers 111111 166666 333333 666666 1666665.
  CHECK(select_uvc_stream(s, z16(848, 480), 400000).frame_interval_100ns == 333333);    // 25 Hz -> 30 Hz
  CHECK(select_uvc_stream(s, z16(848, 480), 250000).frame_interval_100ns == 333333);    // 83333 away vs 83334
  CHECK(select_uvc_stream(s, z16(848, 480), 10).frame_interval_100ns == 111111);        // faster than any: 90 Hz
  CHECK(select_uvc_stream(s, z16(848, 480), 9999999).frame_interval_100ns == 1666665);  // slower than any: 6 Hz
  sel = select_uvc_stream(s, z16(848, 100), 500000);                                    // 848x100 offers 33333 100000
  REQUIRE(sel.ok());
  CHECK(sel.frame_index == 6);
  CHECK(sel.frame_interval_100ns == 100000);
  sel = select_uvc_stream(s, z16(256, 144), 500000);
  CHECK(sel.frame_index == 1);
  CHECK(sel.frame_interval_100ns == 111111);  // 256x144 offers 33333 111111
}

TEST_CASE("selection on the D555: 20 Hz asked at 640x360 gives 15 Hz, the nearer of 30 and 15") {
  const UvcStreamingInterface s = camera_interface("realsense_d555_depth.lsusb.txt");
  const UvcStreamSelection sel = select_uvc_stream(s, z16(640, 360), 500000);
  REQUIRE(sel.ok());
  CHECK(sel.format_index == 1);
  CHECK(sel.frame_index == 3);
  CHECK(sel.frame_interval_100ns == 666666);  // 166666 away; 333333 is 166667 away
  CHECK(select_uvc_stream(s, z16(1280, 720), 500000).frame_index == 5);
}

TEST_CASE("selection refuses an absent size, naming the sizes offered") {
  const UvcStreamSelection sel =
      select_uvc_stream(camera_interface("realsense_d421_depth.lsusb.txt"), z16(320, 240), 333333);
  CHECK(sel.status == UvcTransportStatus::kNotSupported);
  CHECK_THAT(sel.message, Contains("offers no 320x240 Z16 depth frame"));
  CHECK_THAT(sel.message, Contains("256x144, 424x240, 480x270, 640x360, 640x480, 848x100, 848x480, 1280x720"));

  const UvcStreamSelection d555 =
      select_uvc_stream(camera_interface("realsense_d555_depth.lsusb.txt"), z16(848, 480), 333333);
  CHECK(d555.status == UvcTransportStatus::kNotSupported);
  CHECK_THAT(d555.message, Contains("256x144, 448x252, 640x360, 896x504, 1280x720"));
}

TEST_CASE("selection: the amplitude layouts need the camera's GUID, and match a 32-bit format by it") {
  const UvcStreamingInterface s = camera_interface("realsense_d421_depth.lsusb.txt");
  const UvcFrameFormat interleaved{848, 480, UvcPixelLayout::kDepthAmplitudeInterleavedY16};
  UvcStreamSelection sel = select_uvc_stream(s, interleaved, 333333);
  CHECK(sel.status == UvcTransportStatus::kNotSupported);
  CHECK_THAT(sel.message, Contains("no format GUID is known for Z16 depth + Y16 amplitude interleaved"));

  // The D421's second format has its own GUID but 16 bits per pixel: not a 32-bit layout.
  const UvcGuid second = s.formats.at(1).guid;
  sel = select_uvc_stream(s, interleaved, 333333, &second);
  CHECK(sel.status == UvcTransportStatus::kNotSupported);
  CHECK_THAT(sel.message, Contains("has no format for 848x480 Z16 depth + Y16 amplitude interleaved"));
  CHECK_THAT(sel.message, Contains("Z16 2036315a-0000-0010-8000-00aa00389b71 16 bits"));

  UvcStreamingInterface tof = s;
  tof.formats.at(1).bits_per_pixel = 32;
  sel = select_uvc_stream(tof, interleaved, 333333, &second);
  REQUIRE(sel.ok());
  CHECK(sel.format_index == 2);
  CHECK(sel.frame_index == 7);
}

TEST_CASE("a continuous interval range: clamped, then rounded to min + k x step") {
  UvcFrame f;
  f.frame_index = 1;
  f.continuous = true;
  f.min_interval_100ns = 100000;
  f.max_interval_100ns = 1000000;
  f.interval_step_100ns = 50000;
  CHECK(nearest_uvc_frame_interval(f, 333333) == 350000);
  CHECK(nearest_uvc_frame_interval(f, 324999) == 300000);
  CHECK(nearest_uvc_frame_interval(f, 5) == 100000);
  CHECK(nearest_uvc_frame_interval(f, 5000000) == 1000000);
  CHECK(uvc_frame_offers_interval(f, 350000));
  CHECK_FALSE(uvc_frame_offers_interval(f, 333333));
  CHECK_FALSE(uvc_frame_offers_interval(f, 1050000));
  f.max_interval_100ns = 900000;  // 100000 + k x 300000: 100000 400000 700000, and 900000 is off the grid
  f.interval_step_100ns = 300000;
  CHECK(nearest_uvc_frame_interval(f, 900000) == 700000);
  f.interval_step_100ns = 0;  // any value in the range
  CHECK(nearest_uvc_frame_interval(f, 333333) == 333333);

  UvcFrame discrete;
  discrete.discrete_intervals_100ns = {200000, 400000};
  CHECK(nearest_uvc_frame_interval(discrete, 300000) == 200000);  // a tie: the faster rate
}

// A camera's control pipe: remembers the probe set, answers GET_CUR with it as the device would
// change it, and takes the commit; each behaviour of the tests below is one member.
struct FakeCamera : UvcControlChannel {
  struct Call {
    std::uint8_t request_type, request;
    std::uint16_t value, index;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Call> calls;
  UvcProbeCommitBlock probe;
  std::uint32_t max_video_frame_bytes = 848 * 480 * 2;
  std::uint32_t max_payload_bytes = 16384;
  std::function<void(UvcProbeCommitBlock&)> adjust = [](UvcProbeCommitBlock&) {};
  int get_probe_answer_bytes = -1;  // -1: the whole block
  int set_probe_result = 0;         // 0: the whole block; negative: that error
  int commit_result = 0;

  int control_transfer(std::uint8_t request_type, std::uint8_t request, std::uint16_t value, std::uint16_t index,
                       std::span<std::uint8_t> data, unsigned timeout_ms) override {
    CHECK(timeout_ms == kUvcStreamingControlTimeoutMs);
    calls.push_back({request_type, request, value, index, std::vector<std::uint8_t>(data.begin(), data.end())});
    const int whole = static_cast<int>(data.size());
    if (request == kUvcSetCur && value == kUvcVsProbeControl << 8) {
      if (set_probe_result < 0) return set_probe_result;
      REQUIRE(decode_uvc_probe_commit(data, probe));
      return whole;
    }
    if (request == kUvcGetCur && value == kUvcVsProbeControl << 8) {
      UvcProbeCommitBlock answer = probe;
      answer.max_video_frame_bytes = max_video_frame_bytes;
      answer.max_payload_transfer_bytes = max_payload_bytes;
      answer.clock_frequency_hz = 48'000'000;
      adjust(answer);
      REQUIRE(encode_uvc_probe_commit(answer, data));
      return get_probe_answer_bytes < 0 ? whole : get_probe_answer_bytes;
    }
    if (request == kUvcSetCur && value == kUvcVsCommitControl << 8) return commit_result < 0 ? commit_result : whole;
    FAIL("unexpected request " << int(request) << " value " << value);
    return -1;
  }
};

struct Negotiated {
  UvcStreamSelection selection;
  UvcNegotiation result;
};

Negotiated negotiate_848x480(FakeCamera& camera, std::uint32_t interval_100ns = 333333,
                             std::uint16_t bcd_uvc = 0x0150) {
  Negotiated n;
  n.selection = select_uvc_stream(camera_interface("realsense_d421_depth.lsusb.txt"), z16(848, 480), interval_100ns);
  REQUIRE(n.selection.ok());
  n.result = negotiate_uvc_stream(camera, 1, bcd_uvc, n.selection, z16(848, 480).frame_bytes());
  return n;
}

TEST_CASE("negotiation: a camera that accepts gets SET_CUR probe, GET_CUR probe, SET_CUR commit of its answer") {
  FakeCamera camera;
  const Negotiated n = negotiate_848x480(camera);
  REQUIRE(n.result.ok());
  CHECK(n.result.message.empty());
  CHECK_FALSE(n.result.interval_changed_by_device);
  CHECK(n.result.committed.format_index == 1);
  CHECK(n.result.committed.frame_index == 7);
  CHECK(n.result.committed.frame_interval_100ns == 333333);
  CHECK(n.result.committed.max_payload_transfer_bytes == 16384);
  CHECK(n.result.committed.max_video_frame_bytes == 848 * 480 * 2);

  REQUIRE(camera.calls.size() == 3);
  const auto& set_probe = camera.calls[0];
  CHECK(set_probe.request_type == 0x21);
  CHECK(set_probe.request == 0x01);
  CHECK(set_probe.value == 0x0100);
  CHECK(set_probe.index == 1);
  REQUIRE(set_probe.bytes.size() == 48);  // UVC 1.5
  CHECK(set_probe.bytes[0] == 0x01);      // bmHint: dwFrameInterval fixed
  CHECK(set_probe.bytes[1] == 0x00);
  CHECK(set_probe.bytes[2] == 1);
  CHECK(set_probe.bytes[3] == 7);
  CHECK(set_probe.bytes[4] == 0x15);  // 333333 = 0x00051615
  CHECK(set_probe.bytes[5] == 0x16);
  CHECK(set_probe.bytes[6] == 0x05);
  CHECK(set_probe.bytes[7] == 0x00);
  CHECK(camera.calls[1].request_type == 0xa1);
  CHECK(camera.calls[1].request == 0x81);
  CHECK(camera.calls[1].value == 0x0100);
  const auto& commit = camera.calls[2];
  CHECK(commit.request_type == 0x21);
  CHECK(commit.request == 0x01);
  CHECK(commit.value == 0x0200);
  CHECK(commit.index == 1);
  std::vector<std::uint8_t> answer(48, 0);
  REQUIRE(encode_uvc_probe_commit(n.result.committed, answer));
  CHECK(commit.bytes == answer);  // the device's answer, clock and sizes included
}

TEST_CASE("negotiation: a UVC 1.0 or 1.1 camera gets a 26- or 34-byte block") {
  FakeCamera old_camera;
  REQUIRE(negotiate_848x480(old_camera, 333333, 0x0100).result.ok());
  for (const auto& call : old_camera.calls) CHECK(call.bytes.size() == 26);
  FakeCamera camera_11;
  REQUIRE(negotiate_848x480(camera_11, 333333, 0x0110).result.ok());
  for (const auto& call : camera_11.calls) CHECK(call.bytes.size() == 34);
}

TEST_CASE("negotiation: a camera that moves the interval to another it offers is accepted, and it is said") {
  FakeCamera camera;
  camera.adjust = [](UvcProbeCommitBlock& b) { b.frame_interval_100ns = 666666; };
  const Negotiated n = negotiate_848x480(camera);
  REQUIRE(n.result.ok());
  CHECK(n.result.interval_changed_by_device);
  CHECK(n.result.committed.frame_interval_100ns == 666666);
  CHECK_THAT(n.result.message, Contains("moved the frame interval from 333333 to 666666 x 100 ns"));
  REQUIRE(camera.calls.size() == 3);
  CHECK(camera.calls[2].bytes[4] == (666666 & 0xff));  // the committed interval is the device's
}

TEST_CASE("negotiation: an interval the frame does not offer is refused, naming those it does") {
  FakeCamera camera;
  camera.adjust = [](UvcProbeCommitBlock& b) { b.frame_interval_100ns = 500000; };
  const Negotiated n = negotiate_848x480(camera);
  CHECK(n.result.status == UvcTransportStatus::kNegotiationFailed);
  CHECK_THAT(n.result.message, Contains("with format 1, frame 7, interval 500000 x 100 ns"));
  CHECK_THAT(n.result.message, Contains("frame 7 (848x480) does not offer (it offers 111111, 166666, 333333, "
                                        "666666, 1666665)"));
  CHECK(camera.calls.size() == 2);  // nothing committed
}

TEST_CASE("negotiation: a camera that changes the format index is refused before commit") {
  FakeCamera camera;
  camera.adjust = [](UvcProbeCommitBlock& b) { b.format_index = 2; };
  const Negotiated n = negotiate_848x480(camera);
  CHECK(n.result.status == UvcTransportStatus::kNegotiationFailed);
  CHECK_THAT(n.result.message, Contains("the device answered the probe of format 1, frame 7, interval 333333 x 100 "
                                        "ns with format 2, frame 7, interval 333333 x 100 ns"));
  CHECK_THAT(n.result.message, Contains("another format or frame than asked"));
  CHECK(camera.calls.size() == 2);
}

TEST_CASE("negotiation: a short answer to GET_CUR probe is refused with its byte count") {
  FakeCamera camera;
  camera.get_probe_answer_bytes = 26;  // a UVC 1.0 block from a camera that says 1.5
  const Negotiated n = negotiate_848x480(camera);
  CHECK(n.result.status == UvcTransportStatus::kNegotiationFailed);
  CHECK_THAT(n.result.message, Contains("GET_CUR VS_PROBE_CONTROL (48-byte block of UVC 1.50) on interface 1 "
                                        "answered 26 of 48 bytes"));
  CHECK(camera.calls.size() == 2);
}

TEST_CASE("negotiation: a stall on commit is a failed negotiation that names the commit and the stall") {
  FakeCamera camera;
  camera.commit_result = kUvcChannelErrorPipe;
  const Negotiated n = negotiate_848x480(camera);
  CHECK(n.result.status == UvcTransportStatus::kNegotiationFailed);
  CHECK_THAT(n.result.message, Contains("SET_CUR VS_COMMIT_CONTROL (format 1, frame 7, interval 333333 x 100 ns"));
  CHECK_THAT(n.result.message, Contains("after the device accepted the probe failed: LIBUSB_ERROR_PIPE (the device "
                                        "stalled the request: it refused it)"));
  CHECK(camera.calls.size() == 3);
}

TEST_CASE("negotiation: too small a dwMaxVideoFrameSize is refused with both sizes") {
  FakeCamera camera;
  camera.max_video_frame_bytes = 1000;
  const Negotiated n = negotiate_848x480(camera);
  CHECK(n.result.status == UvcTransportStatus::kNegotiationFailed);
  CHECK_THAT(n.result.message,
             Contains("dwMaxVideoFrameSize 1000 bytes, less than the 814080 bytes of a frame 7 (848x480)"));
  CHECK(camera.calls.size() == 2);
}

TEST_CASE("negotiation: no payload size, a device gone and a timeout each say so") {
  FakeCamera no_payload;
  no_payload.max_payload_bytes = 0;
  UvcNegotiation r = negotiate_848x480(no_payload).result;
  CHECK(r.status == UvcTransportStatus::kNegotiationFailed);
  CHECK_THAT(r.message, Contains("dwMaxPayloadTransferSize 0 bytes"));

  FakeCamera gone;
  gone.set_probe_result = kUvcChannelErrorNoDevice;
  r = negotiate_848x480(gone).result;
  CHECK(r.status == UvcTransportStatus::kNoDevice);
  CHECK_THAT(r.message, Contains("SET_CUR VS_PROBE_CONTROL (format 1, frame 7, interval 333333 x 100 ns, 48-byte "
                                 "block of UVC 1.50) on interface 1 failed: LIBUSB_ERROR_NO_DEVICE"));
  CHECK(gone.calls.size() == 1);

  FakeCamera slow;
  slow.set_probe_result = kUvcChannelErrorTimeout;
  r = negotiate_848x480(slow).result;
  CHECK(r.status == UvcTransportStatus::kIoError);
  CHECK_THAT(r.message, Contains("LIBUSB_ERROR_TIMEOUT"));
}

TEST_CASE("alternate setting on the D421 and D555: bulk on alternate setting 0, endpoint 0x82") {
  for (const char* dump : {"realsense_d421_depth.lsusb.txt", "realsense_d555_depth.lsusb.txt"}) {
    INFO(dump);
    const UvcEndpointChoice c = choose_uvc_alternate_setting(camera_interface(dump), 16384);
    REQUIRE(c.ok());
    CHECK_FALSE(c.isochronous);
    CHECK(c.alternate_setting == 0);
    CHECK(c.endpoint.address == 0x82);
    CHECK(c.endpoint.transfer == UvcTransferType::kBulk);
    CHECK(c.endpoint.max_packet_bytes == 1024);
    // Bulk: the payload size does not choose a setting (the device moves what it announced).
    CHECK(choose_uvc_alternate_setting(camera_interface(dump), 4'000'000).ok());
  }
}

UvcEndpoint iso_in(std::uint16_t max_packet, std::uint8_t extra, std::uint8_t burst = 0, std::uint8_t mult = 0) {
  UvcEndpoint e;
  e.address = 0x81;
  e.transfer = UvcTransferType::kIsochronous;
  e.max_packet_bytes = max_packet;
  e.extra_transactions = extra;
  e.superspeed_max_burst = burst;
  e.superspeed_iso_mult = mult;
  return e;
}

TEST_CASE("alternate setting, isochronous: the least bandwidth that carries dwMaxPayloadTransferSize") {
  UvcStreamingInterface s;
  s.interface_number = 1;
  s.header_endpoint_address = 0x81;
  UvcEndpoint out = iso_in(1024, 2);
  out.address = 0x01;  // an OUT endpoint is never the video's
  s.alternate_settings = {
      {0, {}},
      {1, {iso_in(1024, 2)}},        // high speed, 3 transactions: 3072 bytes a microframe
      {2, {iso_in(1024, 0)}},        // 1024
      {3, {iso_in(1024, 0, 3, 1)}},  // SuperSpeed: 1024 x 4 bursts x 2 = 8192
      {4, {out}},
  };
  auto pick = [&](std::uint32_t bytes) { return choose_uvc_alternate_setting(s, bytes); };
  CHECK(pick(1).alternate_setting == 2);
  CHECK(pick(1024).alternate_setting == 2);
  CHECK(pick(1025).alternate_setting == 1);
  CHECK(pick(3072).alternate_setting == 1);
  CHECK(pick(3072).bytes_per_service_interval == 3072);
  CHECK(pick(3073).alternate_setting == 3);
  CHECK(pick(3073).bytes_per_service_interval == 8192);
  CHECK(pick(3073).isochronous);
  const UvcEndpointChoice none = pick(9000);
  CHECK(none.status == UvcTransportStatus::kNotSupported);
  CHECK_THAT(none.message, Contains("interface 1: no isochronous alternate setting moves the 9000 bytes per "
                                    "microframe the device asked for (dwMaxPayloadTransferSize); the largest "
                                    "moves 8192"));

  UvcStreamingInterface empty;
  empty.alternate_settings = {{0, {}}};
  CHECK_THAT(choose_uvc_alternate_setting(empty, 1).message,
             Contains("no bulk IN endpoint in alternate setting 0 and no isochronous IN endpoint"));
}

}  // namespace
}  // namespace respgate::uvc
