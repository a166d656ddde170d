#pragma once
// Rebuilds the raw bytes of a configuration descriptor from the text `lsusb -v` prints for it,
// so that the descriptor parser can be tested on real cameras whose descriptors were published
// only as lsusb output. lsusb prints every field of a descriptor in order, named with the USB
// Hungarian prefix that gives its size (b 1 byte, w 2, dw 4, bcd 2, guid 16, i 1, id 2); the
// exceptions are handled by name (see the .cpp). Lines that are not a field (lsusb's decoded
// explanations) are skipped; lines beginning with '#' are comments.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace respgate::uvc::test {

struct RebuiltDescriptor {
  std::size_t offset_bytes = 0;
  std::uint8_t type = 0;
  std::uint8_t subtype = 0;     // byte 2: meaningful for class-specific descriptors only
  std::size_t field_bytes = 0;  // bytes rebuilt from printed fields; the rest of bLength is zeros
};

struct RebuiltConfiguration {
  std::vector<std::uint8_t> bytes;
  std::vector<RebuiltDescriptor> descriptors;
};

// text: lsusb -v output from "Configuration Descriptor:" on. The configuration's wTotalLength is
// rewritten to the length rebuilt, since a stored dump may hold a part of the configuration only.
// A descriptor whose printed fields take more bytes than its bLength throws std::runtime_error
// (the text was not read as lsusb meant it); fewer are padded with zeros and reported.
[[nodiscard]] RebuiltConfiguration rebuild_configuration_from_lsusb(std::string_view text);

// The file, read whole, from tests/drivers/usb/descriptors/ under $RESPGATE_SOURCE_DIR.
[[nodiscard]] std::string read_descriptor_dump(const std::string& file_name);

}  // namespace respgate::uvc::test
