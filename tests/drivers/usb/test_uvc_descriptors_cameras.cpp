// The UVC descriptor parser (drivers/usb/uvc_descriptors.hpp) on the descriptors of real depth
// cameras: `lsusb -v` dumps published on the linux-media list (tests/drivers/usb/descriptors/,
// README.md there says where each comes from), rebuilt into bytes by lsusb_descriptor_text.hpp.
// Every expected value below was read by hand from the dump named in its test.
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/usb/uvc_descriptors.hpp"

#include "tests/drivers/usb/lsusb_descriptor_text.hpp"

namespace respgate::uvc {
namespace {

using test::read_descriptor_dump;
using test::rebuild_configuration_from_lsusb;
using test::RebuiltConfiguration;

struct FrameSize {
  std::uint16_t width_px;
  std::uint16_t height_px;
  bool operator==(const FrameSize&) const = default;
};

std::vector<FrameSize> sizes_of(const UvcFormat& format) {
  std::vector<FrameSize> sizes;
  for (const UvcFrame& f : format.frames) sizes.push_back({f.width_px, f.height_px});
  return sizes;
}

const UvcFrame& frame_of(const UvcFormat& format, std::uint16_t width_px, std::uint16_t height_px) {
  for (const UvcFrame& f : format.frames) {
    if (f.width_px == width_px && f.height_px == height_px) return f;
  }
  FAIL("no frame " << width_px << "x" << height_px);
  return format.frames.front();
}

void check_rates(const UvcFrame& frame, const std::vector<double>& expected_hz) {
  const std::vector<double> rates = frame.rates_hz();
  REQUIRE(rates.size() == expected_hz.size());
  for (std::size_t i = 0; i < rates.size(); ++i) CHECK(rates[i] == Approx(expected_hz[i]).epsilon(1e-4));
}

// The device's own count of its VideoStreaming class-specific bytes (the input header's
// wTotalLength) against the bytes rebuilt for them: every field size the converter chose for
// them is checked by the camera's arithmetic.
std::size_t rebuilt_streaming_class_bytes(const RebuiltConfiguration& c, std::size_t header_index) {
  std::size_t total = 0;
  for (std::size_t i = header_index; i < c.descriptors.size() && c.descriptors[i].type == 0x24; ++i) {
    total += c.bytes[c.descriptors[i].offset_bytes];
  }
  return total;
}

std::size_t index_of_streaming_input_header(const RebuiltConfiguration& c) {
  for (std::size_t i = 1; i < c.descriptors.size(); ++i) {
    // CS_INTERFACE subtype 1 after a VideoStreaming interface descriptor (class 14, subclass 2)
    const std::size_t previous = c.descriptors[i - 1].offset_bytes;
    if (c.descriptors[i].type == 0x24 && c.descriptors[i].subtype == 0x01 && c.descriptors[i - 1].type == 0x04 &&
        c.bytes[previous + 5] == 0x0e && c.bytes[previous + 6] == 0x02) {
      return i;
    }
  }
  FAIL("no VideoStreaming input header");
  return 0;
}

void check_only_unread_fields_were_padded(const RebuiltConfiguration& c) {
  for (const auto& d : c.descriptors) {
    const std::size_t length = c.bytes[d.offset_bytes];
    // The configuration's MaxPower and the SuperSpeed companion's bmAttributes/wBytesPerInterval
    // are not printed as fields; nothing else may be missing.
    if (d.type == 0x02 || d.type == 0x30) continue;
    INFO("descriptor at byte " << d.offset_bytes << " type " << int(d.type) << " subtype " << int(d.subtype));
    CHECK(d.field_bytes == length);
  }
}

UvcDeviceDescriptors parse(const RebuiltConfiguration& c) {
  return parse_uvc_descriptors(std::span<const std::uint8_t>(c.bytes.data(), c.bytes.size()));
}

TEST_CASE("D421 dump: the rebuilt bytes add up as the camera counts them") {
  const RebuiltConfiguration c =
      rebuild_configuration_from_lsusb(read_descriptor_dump("realsense_d421_depth.lsusb.txt"));
  check_only_unread_fields_were_padded(c);
  // VS input header wTotalLength 0x02f3, VideoControl header wTotalLength 0x005b (the dump).
  CHECK(rebuilt_streaming_class_bytes(c, index_of_streaming_input_header(c)) == 0x02f3);
}

TEST_CASE("D421 dump: the VideoControl header gives UVC 1.5 and a 48 MHz device clock") {
  const UvcDeviceDescriptors d =
      parse(rebuild_configuration_from_lsusb(read_descriptor_dump("realsense_d421_depth.lsusb.txt")));
  REQUIRE(d.status == UvcDescriptorStatus::kOk);
  REQUIRE(d.control_interfaces.size() == 1);
  CHECK(d.control_interfaces[0].interface_number == 0);
  CHECK(d.control_interfaces[0].has_header);
  CHECK(d.control_interfaces[0].uvc_version_bcd == 0x0150);         // bcdUVC 1.50
  CHECK(d.control_interfaces[0].clock_frequency_hz == 48'000'000);  // dwClockFrequency 48.000000MHz
}

TEST_CASE("D421 dump: depth is Z16, frame-based, in eight sizes with their rates") {
  const UvcDeviceDescriptors d =
      parse(rebuild_configuration_from_lsusb(read_descriptor_dump("realsense_d421_depth.lsusb.txt")));
  REQUIRE(d.ok());
  REQUIRE(d.streaming_interfaces.size() == 1);
  const UvcStreamingInterface& s = d.streaming_interfaces[0];
  CHECK(s.interface_number == 1);
  CHECK(s.declared_format_count == 2);
  CHECK(s.header_endpoint_address == 0x82);
  CHECK(s.terminal_link == 4);
  REQUIRE(s.formats.size() == 2);

  const UvcFormat& depth = s.formats[0];
  CHECK(depth.kind == UvcFormatKind::kFrameBased);
  CHECK(depth.pixel_code == UvcPixelCode::kZ16);
  CHECK(format_uvc_guid(depth.guid) == "2036315a-0000-0010-8000-00aa00389b71");
  CHECK(depth.bits_per_pixel == 16);
  CHECK(depth.declared_frame_count == 8);
  CHECK(sizes_of(depth) ==
        std::vector<FrameSize>{
            {256, 144}, {424, 240}, {480, 270}, {640, 360}, {640, 480}, {848, 100}, {848, 480}, {1280, 720}});
  // dwFrameInterval 111111 166666 333333 666666 1666665 (100 ns units)
  check_rates(frame_of(depth, 848, 480), {90, 60, 30, 15, 6});
  CHECK(frame_of(depth, 848, 480).default_interval_100ns == 111111);
  check_rates(frame_of(depth, 848, 100), {300, 100});  // 33333 100000
  check_rates(frame_of(depth, 1280, 720), {30, 15, 6});
  check_rates(frame_of(depth, 256, 144), {300, 90});
}

TEST_CASE("D421 dump: the second depth format's GUID is unknown and kept as the dump prints it") {
  const UvcDeviceDescriptors d =
      parse(rebuild_configuration_from_lsusb(read_descriptor_dump("realsense_d421_depth.lsusb.txt")));
  REQUIRE(d.ok());
  const UvcFormat& second = d.streaming_interfaces.at(0).formats.at(1);
  CHECK(second.pixel_code == UvcPixelCode::kUnknown);
  CHECK(format_uvc_guid(second.guid) == "00000050-0000-0010-8000-00aa00389b71");
  CHECK(second.frames.size() == 8);
}

TEST_CASE("D421 dump: depth streams over one bulk endpoint, SuperSpeed burst 15") {
  const UvcDeviceDescriptors d =
      parse(rebuild_configuration_from_lsusb(read_descriptor_dump("realsense_d421_depth.lsusb.txt")));
  REQUIRE(d.ok());
  const auto& settings = d.streaming_interfaces.at(0).alternate_settings;
  REQUIRE(settings.size() == 1);
  CHECK(settings[0].alternate_setting == 0);
  REQUIRE(settings[0].endpoints.size() == 1);
  const UvcEndpoint& e = settings[0].endpoints[0];
  CHECK(e.address == 0x82);
  CHECK(e.transfer == UvcTransferType::kBulk);
  CHECK(e.max_packet_bytes == 1024);
  CHECK(e.extra_transactions == 0);
  CHECK(e.superspeed_max_burst == 15);
  CHECK(e.bytes_per_service_interval() == 1024 * 16);
}

TEST_CASE("D555 dump: the rebuilt bytes add up as the camera counts them") {
  const RebuiltConfiguration c =
      rebuild_configuration_from_lsusb(read_descriptor_dump("realsense_d555_depth.lsusb.txt"));
  check_only_unread_fields_were_padded(c);
  CHECK(rebuilt_streaming_class_bytes(c, index_of_streaming_input_header(c)) == 0x00f2);  // wTotalLength 0x00f2
}

TEST_CASE("D555 dump: one Z16 format in five sizes, a 48 MHz clock, one bulk endpoint") {
  const UvcDeviceDescriptors d =
      parse(rebuild_configuration_from_lsusb(read_descriptor_dump("realsense_d555_depth.lsusb.txt")));
  REQUIRE(d.ok());
  REQUIRE(d.control_interfaces.size() == 1);
  CHECK(d.control_interfaces[0].clock_frequency_hz == 48'000'000);
  REQUIRE(d.streaming_interfaces.size() == 1);
  const UvcStreamingInterface& s = d.streaming_interfaces[0];
  REQUIRE(s.formats.size() == 1);
  const UvcFormat& depth = s.formats[0];
  CHECK(depth.pixel_code == UvcPixelCode::kZ16);
  CHECK(sizes_of(depth) == std::vector<FrameSize>{{256, 144}, {448, 252}, {640, 360}, {896, 504}, {1280, 720}});
  check_rates(frame_of(depth, 256, 144), {90});             // 111111
  check_rates(frame_of(depth, 640, 360), {60, 30, 15, 5});  // 166666 333333 666666 2000000
  check_rates(frame_of(depth, 1280, 720), {30, 15, 5});     // 333333 666666 2000000
  CHECK(frame_of(depth, 896, 504).default_interval_100ns == 166666);
  REQUIRE(s.alternate_settings.size() == 1);
  REQUIRE(s.alternate_settings[0].endpoints.size() == 1);
  CHECK(s.alternate_settings[0].endpoints[0].transfer == UvcTransferType::kBulk);
  CHECK(s.alternate_settings[0].endpoints[0].address == 0x82);
}

}  // namespace
}  // namespace respgate::uvc
