// The UVC descriptor parser (drivers/usb/uvc_descriptors.hpp) on descriptors built here, field by
// field after UVC 1.5: the layouts no camera dump in descriptors/ has (uncompressed formats,
// continuous intervals, isochronous alternate settings), and every malformed descriptor it must
// name with the offset of the descriptor in error. The bytes are handed over in a heap block of
// exactly their size, so that a read past the end is caught under AddressSanitizer.
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/usb/uvc_descriptors.hpp"

#include "tests/drivers/usb/lsusb_descriptor_text.hpp"

namespace respgate::uvc {
namespace {

using Descriptor = std::vector<std::uint8_t>;

void put_le(Descriptor& d, std::uint32_t value, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) d.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

// bLength is filled in: the descriptor's own size.
Descriptor descriptor(std::initializer_list<std::uint8_t> after_length) {
  Descriptor d{0};
  d.insert(d.end(), after_length);
  d[0] = static_cast<std::uint8_t>(d.size());
  return d;
}

Descriptor interface(std::uint8_t number, std::uint8_t alternate, std::uint8_t subclass, std::uint8_t endpoints) {
  return descriptor({0x04, number, alternate, endpoints, 0x0e, subclass, 0x00, 0x00});
}

Descriptor control_header(std::uint32_t clock_hz) {
  Descriptor d{0, 0x24, 0x01, 0x10, 0x01, 0x0d, 0x00};  // bcdUVC 1.10, wTotalLength 13
  put_le(d, clock_hz, 4);
  d.insert(d.end(), {0x01, 0x01});  // bInCollection 1, baInterfaceNr(0) 1
  d[0] = static_cast<std::uint8_t>(d.size());
  return d;
}

Descriptor input_header(std::uint8_t formats, std::uint8_t endpoint) {
  return descriptor({0x24, 0x01, formats, 0x00, 0x00, endpoint, 0x00, 0x02, 0x00, 0x00, 0x00, 0x01, 0x00});
}

constexpr UvcGuid kY16Guid{'Y', '1', '6', ' ', 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71};

Descriptor uncompressed_format(std::uint8_t index, std::uint8_t frames, const UvcGuid& guid = kY16Guid) {
  Descriptor d{0, 0x24, 0x04, index, frames};
  d.insert(d.end(), guid.begin(), guid.end());
  d.insert(d.end(), {16, 1, 0, 0, 0, 0});  // bBitsPerPixel, bDefaultFrameIndex, aspect, interlace, copy
  d[0] = static_cast<std::uint8_t>(d.size());
  return d;
}

Descriptor uncompressed_frame(std::uint8_t index, std::uint16_t width, std::uint16_t height,
                              std::vector<std::uint32_t> intervals_100ns, bool continuous = false) {
  Descriptor d{0, 0x24, 0x05, index, 0x00};
  put_le(d, width, 2);
  put_le(d, height, 2);
  put_le(d, 1'000'000, 4);              // dwMinBitRate
  put_le(d, 100'000'000, 4);            // dwMaxBitRate
  put_le(d, width * height * 2u, 4);    // dwMaxVideoFrameBufferSize
  put_le(d, intervals_100ns.at(0), 4);  // dwDefaultFrameInterval
  d.push_back(continuous ? 0 : static_cast<std::uint8_t>(intervals_100ns.size()));
  for (std::uint32_t interval : intervals_100ns) put_le(d, interval, 4);
  d[0] = static_cast<std::uint8_t>(d.size());
  return d;
}

Descriptor endpoint(std::uint8_t address, std::uint8_t attributes, std::uint16_t max_packet) {
  Descriptor d{7, 0x05, address, attributes};
  put_le(d, max_packet, 2);
  d.push_back(1);
  return d;
}

Descriptor configuration_header() { return {9, 0x02, 0, 0, 2, 1, 0, 0x80, 250}; }

// The configuration descriptor followed by the given ones, wTotalLength set to the whole.
std::vector<std::uint8_t> configuration(const std::vector<Descriptor>& descriptors) {
  std::vector<std::uint8_t> bytes = configuration_header();
  for (const Descriptor& d : descriptors) bytes.insert(bytes.end(), d.begin(), d.end());
  bytes[2] = static_cast<std::uint8_t>(bytes.size() & 0xff);
  bytes[3] = static_cast<std::uint8_t>(bytes.size() >> 8);
  return bytes;
}

std::size_t offset_of(const std::vector<Descriptor>& descriptors, std::size_t index) {
  std::size_t offset = 9;
  for (std::size_t i = 0; i < index; ++i) offset += descriptors[i].size();
  return offset;
}

// A copy in a heap block of exactly the bytes' size: one byte read past it is a heap overflow.
UvcDeviceDescriptors parse_exact(const std::vector<std::uint8_t>& bytes) {
  auto block = std::make_unique<std::uint8_t[]>(bytes.size());
  std::copy(bytes.begin(), bytes.end(), block.get());
  return parse_uvc_descriptors(std::span<const std::uint8_t>(block.get(), bytes.size()));
}

std::vector<Descriptor> camera_with_isochronous_settings() {
  return {interface(0, 0, 0x01, 0),
          control_header(30'000'000),
          interface(1, 0, 0x02, 0),
          input_header(1, 0x81),
          uncompressed_format(1, 2),
          uncompressed_frame(1, 320, 240, {333333, 666666}),
          uncompressed_frame(2, 640, 480, {333333, 10'000'000, 333333}, /*continuous=*/true),
          interface(1, 1, 0x02, 1),
          endpoint(0x81, 0x05, 0x0400),  // isochronous, 1024 bytes, 1 transaction
          interface(1, 2, 0x02, 1),
          endpoint(0x81, 0x05, 0x1400)};  // 1024 bytes, 2 extra transactions (high bandwidth)
}

TEST_CASE("an uncompressed Y16 format: GUID recognised, discrete and continuous intervals read") {
  const UvcDeviceDescriptors d = parse_exact(configuration(camera_with_isochronous_settings()));
  REQUIRE(d.status == UvcDescriptorStatus::kOk);
  CHECK(d.control_interfaces.at(0).clock_frequency_hz == 30'000'000);
  CHECK(d.control_interfaces.at(0).uvc_version_bcd == 0x0110);
  const UvcFormat& format = d.streaming_interfaces.at(0).formats.at(0);
  CHECK(format.kind == UvcFormatKind::kUncompressed);
  CHECK(format.pixel_code == UvcPixelCode::kY16);
  REQUIRE(format.frames.size() == 2);
  CHECK(format.frames[0].discrete_intervals_100ns == std::vector<std::uint32_t>{333333, 666666});
  CHECK(format.frames[0].rates_hz().at(1) == Approx(15.0));
  const UvcFrame& continuous = format.frames[1];
  CHECK(continuous.continuous);
  CHECK(continuous.min_interval_100ns == 333333);
  CHECK(continuous.max_interval_100ns == 10'000'000);
  CHECK(continuous.interval_step_100ns == 333333);
  REQUIRE(continuous.rates_hz().size() == 2);
  CHECK(continuous.rates_hz()[0] == Approx(30.0));
  CHECK(continuous.rates_hz()[1] == Approx(1.0));
}

TEST_CASE("isochronous alternate settings: each with its endpoint, high-bandwidth packets counted") {
  const UvcDeviceDescriptors d = parse_exact(configuration(camera_with_isochronous_settings()));
  REQUIRE(d.ok());
  const auto& settings = d.streaming_interfaces.at(0).alternate_settings;
  REQUIRE(settings.size() == 3);
  CHECK(settings[0].endpoints.empty());  // alternate setting 0 of an isochronous interface has no bandwidth
  CHECK(settings[1].alternate_setting == 1);
  CHECK(settings[1].endpoints.at(0).transfer == UvcTransferType::kIsochronous);
  CHECK(settings[1].endpoints.at(0).bytes_per_service_interval() == 1024);
  CHECK(settings[2].endpoints.at(0).max_packet_bytes == 1024);
  CHECK(settings[2].endpoints.at(0).extra_transactions == 2);
  CHECK(settings[2].endpoints.at(0).bytes_per_service_interval() == 3072);
}

TEST_CASE("the depth GUIDs of the Linux driver's table are recognised, byte order as on the wire") {
  // Byte for byte as include/linux/usb/uvc.h defines them.
  const UvcGuid z16{'Z', '1', '6', ' ', 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71};
  const UvcGuid invz{'I', 'N', 'V', 'Z', 0x90, 0x2d, 0x58, 0x4a, 0x92, 0x0b, 0x77, 0x3f, 0x1f, 0x2c, 0x55, 0x6b};
  const UvcGuid inzi{'I', 'N', 'Z', 'I', 0x66, 0x1a, 0x42, 0xa2, 0x90, 0x65, 0xd0, 0x18, 0x14, 0xa8, 0xef, 0x8a};
  const UvcGuid y12i{'Y', '1', '2', 'I', 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71};
  CHECK(identify_uvc_pixel_format(z16) == UvcPixelCode::kZ16);
  CHECK(identify_uvc_pixel_format(invz) == UvcPixelCode::kInvz);
  CHECK(identify_uvc_pixel_format(inzi) == UvcPixelCode::kInzi);
  CHECK(identify_uvc_pixel_format(y12i) == UvcPixelCode::kY12I);
  // The kernel logs an unknown Z16 as "2036315a-0000-0010-8000-00aa00389b71": the first three
  // groups little endian, as lsusb prints them too.
  CHECK(format_uvc_guid(z16) == "2036315a-0000-0010-8000-00aa00389b71");
  UvcGuid byte_order_swapped = z16;
  std::swap(byte_order_swapped[0], byte_order_swapped[3]);
  CHECK(identify_uvc_pixel_format(byte_order_swapped) == UvcPixelCode::kUnknown);
}

TEST_CASE("a GUID as lsusb prints it is read back into the descriptor's bytes; other text is refused") {
  const UvcGuid invz{'I', 'N', 'V', 'Z', 0x90, 0x2d, 0x58, 0x4a, 0x92, 0x0b, 0x77, 0x3f, 0x1f, 0x2c, 0x55, 0x6b};
  const auto parsed = parse_uvc_guid(format_uvc_guid(invz));
  REQUIRE(parsed.has_value());
  CHECK(*parsed == invz);
  const auto upper = parse_uvc_guid("2036315A-0000-0010-8000-00AA00389B71");
  REQUIRE(upper.has_value());
  CHECK(identify_uvc_pixel_format(*upper) == UvcPixelCode::kZ16);
  CHECK_FALSE(parse_uvc_guid("").has_value());
  CHECK_FALSE(parse_uvc_guid("2036315a00000010800000aa00389b71").has_value());      // no dashes
  CHECK_FALSE(parse_uvc_guid("2036315a-0000-0010-8000-00aa00389b7g").has_value());  // not hex
  CHECK_FALSE(parse_uvc_guid("2036315a-00000-010-8000-00aa00389b71").has_value());  // dash misplaced
}

TEST_CASE("no bytes, or a first descriptor that is not a configuration, is refused at byte 0") {
  CHECK(parse_exact({}).status == UvcDescriptorStatus::kEmpty);
  CHECK(parse_exact({0x12, 0x01, 0x00, 0x02}).status ==
        UvcDescriptorStatus::kNotAConfiguration);  // a device descriptor
  CHECK(parse_exact({0x09}).status == UvcDescriptorStatus::kTruncatedDescriptor);
  CHECK(parse_exact({0x09, 0x02, 0x09, 0x00}).status == UvcDescriptorStatus::kLengthBeyondEnd);
  CHECK(parse_exact({0x04, 0x02, 0x04, 0x00}).status == UvcDescriptorStatus::kDescriptorTooShort);
}

TEST_CASE("wTotalLength beyond the bytes received: the configuration is truncated") {
  std::vector<std::uint8_t> bytes = configuration(camera_with_isochronous_settings());
  bytes.resize(bytes.size() - 5);  // wTotalLength still counts the 5 bytes cut off
  const UvcDeviceDescriptors d = parse_exact(bytes);
  CHECK(d.status == UvcDescriptorStatus::kTotalLengthBeyondData);
  CHECK(d.error_offset_bytes == 0);
}

TEST_CASE("a descriptor cut off by the end of the configuration is named at its offset") {
  const auto descriptors = camera_with_isochronous_settings();
  std::vector<std::uint8_t> bytes = configuration(descriptors);
  bytes.resize(bytes.size() - 3);  // into the last endpoint descriptor
  bytes[2] = static_cast<std::uint8_t>(bytes.size());
  bytes[3] = static_cast<std::uint8_t>(bytes.size() >> 8);
  const UvcDeviceDescriptors d = parse_exact(bytes);
  CHECK(d.status == UvcDescriptorStatus::kLengthBeyondEnd);
  CHECK(d.error_offset_bytes == offset_of(descriptors, descriptors.size() - 1));
}

TEST_CASE("bLength 0 ends the parse instead of looping on the same byte") {
  auto descriptors = camera_with_isochronous_settings();
  descriptors[4][0] = 0;  // the format descriptor
  const UvcDeviceDescriptors d = parse_exact(configuration(descriptors));
  CHECK(d.status == UvcDescriptorStatus::kLengthTooSmall);
  CHECK(d.error_offset_bytes == offset_of(descriptors, 4));
}

TEST_CASE("bLength past the end of the configuration is named, not followed") {
  auto descriptors = camera_with_isochronous_settings();
  descriptors.back()[0] = 0xff;
  const UvcDeviceDescriptors d = parse_exact(configuration(descriptors));
  CHECK(d.status == UvcDescriptorStatus::kLengthBeyondEnd);
  CHECK(d.error_offset_bytes == offset_of(descriptors, descriptors.size() - 1));
}

TEST_CASE("one byte left where a descriptor would begin is a truncated descriptor") {
  auto descriptors = camera_with_isochronous_settings();
  descriptors.push_back({0x07});
  const UvcDeviceDescriptors d = parse_exact(configuration(descriptors));
  CHECK(d.status == UvcDescriptorStatus::kTruncatedDescriptor);
  CHECK(d.error_offset_bytes == offset_of(descriptors, descriptors.size() - 1));
}

TEST_CASE("a frame descriptor before any format descriptor is refused") {
  const std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0), input_header(1, 0x81),
                                            uncompressed_frame(1, 320, 240, {333333}), uncompressed_format(1, 1)};
  const UvcDeviceDescriptors d = parse_exact(configuration(descriptors));
  CHECK(d.status == UvcDescriptorStatus::kFrameBeforeFormat);
  CHECK(d.error_offset_bytes == offset_of(descriptors, 2));
}

TEST_CASE("a format of one interface does not take the frames of the next interface") {
  const std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0), uncompressed_format(1, 1),
                                            interface(2, 0, 0x02, 0), uncompressed_frame(1, 320, 240, {333333})};
  CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kFrameBeforeFormat);
}

TEST_CASE("an uncompressed frame under an MJPEG format does not match its format") {
  const Descriptor mjpeg_format = descriptor({0x24, 0x06, 1, 1, 0x01, 1, 0, 0, 0, 0});
  const std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0), mjpeg_format,
                                            uncompressed_frame(1, 320, 240, {333333})};
  CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kFrameDoesNotMatchFormat);
}

TEST_CASE("more formats than the limit are refused at the first one too many") {
  std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0)};
  for (std::size_t i = 0; i <= kMaxUvcFormats; ++i) {
    descriptors.push_back(uncompressed_format(static_cast<std::uint8_t>(i + 1), 0));
  }
  const UvcDeviceDescriptors d = parse_exact(configuration(descriptors));
  CHECK(d.status == UvcDescriptorStatus::kTooManyFormats);
  CHECK(d.error_offset_bytes == offset_of(descriptors, descriptors.size() - 1));
  CHECK(d.streaming_interfaces.at(0).formats.size() == kMaxUvcFormats);
}

TEST_CASE("more frames in one format than the limit are refused") {
  std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0), uncompressed_format(1, 255)};
  for (std::size_t i = 0; i <= kMaxUvcFramesPerFormat; ++i) {
    descriptors.push_back(uncompressed_frame(static_cast<std::uint8_t>(i + 1), 16, 16, {333333}));
  }
  CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kTooManyFrames);
}

TEST_CASE("descriptors shorter than their fixed fields are refused before a field is read") {
  SECTION("a format") {
    Descriptor format = uncompressed_format(1, 1);
    format.resize(20);
    format[0] = 20;
    const std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0), format};
    CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kDescriptorTooShort);
  }
  SECTION("a frame announcing more intervals than its bLength holds") {
    Descriptor frame = uncompressed_frame(1, 320, 240, {333333});
    frame[25] = 5;  // bFrameIntervalType 5, room for 1
    const std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0), uncompressed_format(1, 1), frame};
    CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kDescriptorTooShort);
  }
  SECTION("a VideoControl header") {
    const std::vector<Descriptor> descriptors{interface(0, 0, 0x01, 0), descriptor({0x24, 0x01, 0x10, 0x01})};
    CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kDescriptorTooShort);
  }
  SECTION("an endpoint") {
    const std::vector<Descriptor> descriptors{interface(1, 1, 0x02, 1), descriptor({0x05, 0x81, 0x05})};
    CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kDescriptorTooShort);
  }
}

TEST_CASE("a frame interval of 0 is refused: it would be an infinite rate") {
  const std::vector<Descriptor> descriptors{interface(1, 0, 0x02, 0), uncompressed_format(1, 1),
                                            uncompressed_frame(1, 320, 240, {333333, 0})};
  CHECK(parse_exact(configuration(descriptors)).status == UvcDescriptorStatus::kZeroFrameInterval);
}

TEST_CASE("every truncation and every byte set to 0 or 0xff of a real camera's bytes parses safely") {
  // Under AddressSanitizer this is the check that no corruption leads to a read out of bounds;
  // without it, that every one ends in a status and never in a crash or a hang.
  const auto real =
      test::rebuild_configuration_from_lsusb(test::read_descriptor_dump("realsense_d421_depth.lsusb.txt"));
  std::size_t refused = 0;
  for (std::size_t length = 0; length < real.bytes.size(); ++length) {
    std::vector<std::uint8_t> cut(real.bytes.begin(), real.bytes.begin() + static_cast<std::ptrdiff_t>(length));
    if (cut.size() >= 4) {
      cut[2] = static_cast<std::uint8_t>(length);
      cut[3] = static_cast<std::uint8_t>(length >> 8);
    }
    if (!parse_exact(cut).ok()) ++refused;
  }
  for (std::size_t at = 0; at < real.bytes.size(); ++at) {
    for (std::uint8_t value : {std::uint8_t{0x00}, std::uint8_t{0xff}}) {
      std::vector<std::uint8_t> corrupt = real.bytes;
      corrupt[at] = value;
      (void)parse_exact(corrupt);
    }
  }
  CHECK(refused > 0);  // most cuts end inside a descriptor
  CHECK(parse_exact(real.bytes).ok());
}

TEST_CASE("every status has its own text") {
  std::vector<std::string> texts;
  for (std::size_t i = 0; i < kUvcDescriptorStatusCount; ++i) {
    texts.emplace_back(to_string(static_cast<UvcDescriptorStatus>(i)));
  }
  std::sort(texts.begin(), texts.end());
  CHECK(std::adjacent_find(texts.begin(), texts.end()) == texts.end());
  CHECK(std::find(texts.begin(), texts.end(), "?") == texts.end());
}

}  // namespace
}  // namespace respgate::uvc
