// The UVC payload header parser (drivers/usb/uvc_payload.hpp) against the layout of UVC 1.5,
// section 2.4.3.3: fields in place, flags decoded, every malformed header named.
#include <cstdint>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/usb/uvc_payload.hpp"

#include "tests/drivers/usb/uvc_payload_builder.hpp"
#include "tests/support/allocation_counter.hpp"

namespace respgate::uvc {
namespace {

using test::build_payload;
using test::counting_bytes;
using test::PayloadSpec;

UvcPayload parse(const std::vector<std::uint8_t>& bytes, UvcHeaderPolicy policy = UvcHeaderPolicy::kAcceptExtension) {
  return parse_uvc_payload(std::span<const std::uint8_t>(bytes.data(), bytes.size()), policy);
}

TEST_CASE("a two-byte header with data: flags decoded, data is everything after the header") {
  PayloadSpec spec;
  spec.frame_id = true;
  spec.end_of_frame = true;
  spec.data = counting_bytes(10, 7);
  const auto bytes = build_payload(spec);
  const UvcPayload p = parse(bytes);
  REQUIRE(p.status == UvcPayloadStatus::kOk);
  CHECK(p.header_length_bytes == 2);
  CHECK(p.frame_id);
  CHECK(p.end_of_frame);
  CHECK_FALSE(p.error);
  CHECK_FALSE(p.still_image);
  CHECK_FALSE(p.has_presentation_time);
  CHECK_FALSE(p.has_source_clock);
  CHECK(p.header_extension.empty());
  REQUIRE(p.data.size() == 10);
  CHECK(p.data.data() == bytes.data() + 2);
  CHECK(std::vector<std::uint8_t>(p.data.begin(), p.data.end()) == spec.data);
}

TEST_CASE("PTS and SCR are read little endian at their offsets, the SOF counter keeps 11 bits") {
  PayloadSpec spec;
  spec.presentation_time_ticks = 0x11223344u;
  spec.source_clock = UvcSourceClock{0xA1B2C3D4u, 0xFFFF};  // 5 reserved bits set: not the counter's
  spec.data = counting_bytes(3);
  const UvcPayload p = parse(build_payload(spec));
  REQUIRE(p.ok());
  CHECK(p.header_length_bytes == 12);
  CHECK(p.has_presentation_time);
  CHECK(p.presentation_time_ticks == 0x11223344u);
  CHECK(p.has_source_clock);
  CHECK(p.source_clock.source_time_clock_ticks == 0xA1B2C3D4u);
  CHECK(p.source_clock.sof_counter == 0x07FF);
  CHECK(p.data.size() == 3);
}

TEST_CASE("an SCR without a PTS sits right after bmHeaderInfo") {
  PayloadSpec spec;
  spec.source_clock = UvcSourceClock{123456789u, 1000};
  const UvcPayload p = parse(build_payload(spec));
  REQUIRE(p.ok());
  CHECK(p.header_length_bytes == 8);
  CHECK_FALSE(p.has_presentation_time);
  CHECK(p.source_clock.source_time_clock_ticks == 123456789u);
  CHECK(p.source_clock.sof_counter == 1000);
}

TEST_CASE("a header-only payload is valid and carries no data") {
  PayloadSpec spec;
  spec.end_of_frame = true;
  spec.presentation_time_ticks = 5;
  const UvcPayload p = parse(build_payload(spec));
  REQUIRE(p.ok());
  CHECK(p.end_of_frame);
  CHECK(p.data.empty());
}

TEST_CASE("the error and still-image bits are reported") {
  PayloadSpec spec;
  spec.error = true;
  spec.still_image = true;
  const UvcPayload p = parse(build_payload(spec));
  REQUIRE(p.ok());
  CHECK(p.error);
  CHECK(p.still_image);
}

TEST_CASE("vendor bytes after the standard fields: handed out as the extension, or refused when strict") {
  PayloadSpec spec;
  spec.presentation_time_ticks = 1;
  spec.extension = {0xDE, 0xAD, 0xBE, 0xEF};
  spec.data = counting_bytes(6);
  const auto bytes = build_payload(spec);
  const UvcPayload accepted = parse(bytes);
  REQUIRE(accepted.ok());
  CHECK(accepted.header_length_bytes == 10);
  CHECK(std::vector<std::uint8_t>(accepted.header_extension.begin(), accepted.header_extension.end()) ==
        spec.extension);
  CHECK(accepted.data.size() == 6);
  CHECK(parse(bytes, UvcHeaderPolicy::kStrict).status == UvcPayloadStatus::kHeaderExtensionRefused);
}

TEST_CASE("nothing received, or a single byte: no header to read") {
  CHECK(parse({}).status == UvcPayloadStatus::kEmptyTransfer);
  CHECK(parse({2}).status == UvcPayloadStatus::kTruncatedHeader);
}

TEST_CASE("bHeaderLength 0 or 1 is refused: it must count itself and bmHeaderInfo") {
  for (int length : {0, 1}) {
    PayloadSpec spec;
    spec.header_length_override = static_cast<std::uint8_t>(length);
    spec.data = counting_bytes(4);
    const UvcPayload p = parse(build_payload(spec));
    CHECK(p.status == UvcPayloadStatus::kHeaderLengthTooSmall);
    CHECK(p.data.empty());
  }
}

TEST_CASE("bHeaderLength beyond the bytes received is refused") {
  PayloadSpec spec;
  spec.presentation_time_ticks = 1;
  spec.header_length_override = 40;
  spec.data = counting_bytes(4);  // 6 + 4 bytes received, header claims 40
  CHECK(parse(build_payload(spec)).status == UvcPayloadStatus::kHeaderLengthBeyondPayload);
}

TEST_CASE("bHeaderLength too short for the PTS and SCR its flags announce is refused") {
  PayloadSpec spec;
  spec.presentation_time_ticks = 1;
  spec.source_clock = UvcSourceClock{2, 3};
  spec.data = counting_bytes(8);
  for (int length : {2, 6, 11}) {
    spec.header_length_override = static_cast<std::uint8_t>(length);
    INFO("bHeaderLength " << length);
    CHECK(parse(build_payload(spec)).status == UvcPayloadStatus::kHeaderTooShortForFields);
  }
}

TEST_CASE("a header without the end-of-header bit is refused") {
  PayloadSpec spec;
  spec.end_of_header = false;
  spec.data = counting_bytes(4);
  const UvcPayload p = parse(build_payload(spec));
  CHECK(p.status == UvcPayloadStatus::kEndOfHeaderMissing);
  CHECK(p.data.empty());
}

TEST_CASE("every status has a message of its own") {
  for (std::size_t i = 0; i < kUvcPayloadStatusCount; ++i) {
    const char* text = to_string(static_cast<UvcPayloadStatus>(i));
    CHECK(std::string(text) != "unknown payload status");
    for (std::size_t j = 0; j < i; ++j) CHECK(std::string(text) != to_string(static_cast<UvcPayloadStatus>(j)));
  }
}

TEST_CASE("parsing allocates nothing") {
  PayloadSpec spec;
  spec.presentation_time_ticks = 9;
  spec.source_clock = UvcSourceClock{1, 2};
  spec.data = counting_bytes(512);
  const auto bytes = build_payload(spec);
  t_allocations = 0;
  t_count_allocations = true;
  std::size_t data_bytes = 0;
  for (int i = 0; i < 100; ++i) data_bytes += parse(bytes).data.size();
  t_count_allocations = false;
  CHECK(data_bytes == 100 * 512);
  CHECK(t_allocations == 0);
}

}  // namespace
}  // namespace respgate::uvc
