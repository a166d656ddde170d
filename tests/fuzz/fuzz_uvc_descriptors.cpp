// libFuzzer target of the UVC descriptor parser (drivers/usb/uvc_descriptors.hpp): the bytes a
// hostile or broken device could send as its configuration descriptor. Byte 0 chooses how the
// rest is handed over: as the whole configuration (the header fuzzed too), or after a valid
// 9-byte configuration header whose wTotalLength covers it (so that the fuzzer spends its time
// in the descriptors behind the header). Checked on every input, beyond the sanitizers: the
// error offset lies inside the input, and what an accepted parse holds keeps to the limits.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "drivers/usb/uvc_descriptors.hpp"

using namespace respgate::uvc;

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

void check(const UvcDeviceDescriptors& d, std::size_t size) {
  require(d.ok() ? d.error_offset_bytes == 0 : d.error_offset_bytes <= size);
  require(d.control_interfaces.size() + d.streaming_interfaces.size() <= kMaxUvcInterfaces);
  for (const UvcStreamingInterface& s : d.streaming_interfaces) {
    require(s.formats.size() <= kMaxUvcFormats);
    require(s.alternate_settings.size() <= kMaxUvcAlternateSettings);
    for (const UvcAlternateSetting& a : s.alternate_settings) require(a.endpoints.size() <= kMaxUvcEndpointsPerSetting);
    for (const UvcFormat& f : s.formats) {
      require(f.frames.size() <= kMaxUvcFramesPerFormat);
      for (const UvcFrame& frame : f.frames) {
        for (std::uint32_t interval : frame.discrete_intervals_100ns) require(interval != 0);
        require(!frame.continuous || frame.min_interval_100ns != 0);
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool behind_valid_header = (data[0] & 1) != 0;
  std::vector<std::uint8_t> bytes;
  if (behind_valid_header) {
    const std::size_t total = 9 + (size - 1);
    if (total > 0xffff) return 0;
    bytes = {9,    0x02, static_cast<std::uint8_t>(total & 0xff), static_cast<std::uint8_t>(total >> 8), 1, 1, 0,
             0x80, 250};
  }
  bytes.insert(bytes.end(), data + 1, data + size);
  bytes.shrink_to_fit();
  check(parse_uvc_descriptors(bytes), bytes.size());
  return 0;
}
