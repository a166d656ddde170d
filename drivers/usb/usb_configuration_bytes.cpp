// See the header. Lengths are written as libusb parsed them; a negative extra_length (libusb
// never gives one) is treated as none.
#include "drivers/usb/usb_configuration_bytes.hpp"

#include <cstddef>
#include <cstring>

namespace respgate::usb {

namespace {

void append_extra(std::vector<std::uint8_t>& out, const unsigned char* extra, int extra_length) {
  if (extra == nullptr || extra_length <= 0) return;
  // Grown, then copied into, not out.insert(out.end(), extra, extra + extra_length): GCC 12 at -O3
  // inlines that insert's reallocation into a move of the (empty) tail past the 9-byte header
  // and warns about it (a known false -Warray-bounds).
  const std::size_t at = out.size();
  out.resize(at + static_cast<std::size_t>(extra_length));
  std::memcpy(out.data() + at, extra, static_cast<std::size_t>(extra_length));
}

void append_endpoint(std::vector<std::uint8_t>& out, const libusb_endpoint_descriptor& e) {
  out.insert(out.end(), {LIBUSB_DT_ENDPOINT_SIZE, LIBUSB_DT_ENDPOINT, e.bEndpointAddress, e.bmAttributes,
                         static_cast<std::uint8_t>(e.wMaxPacketSize & 0xff),
                         static_cast<std::uint8_t>(e.wMaxPacketSize >> 8), e.bInterval});
  append_extra(out, e.extra, e.extra_length);
}

void append_interface(std::vector<std::uint8_t>& out, const libusb_interface_descriptor& d) {
  out.insert(out.end(), {LIBUSB_DT_INTERFACE_SIZE, LIBUSB_DT_INTERFACE, d.bInterfaceNumber, d.bAlternateSetting,
                         d.bNumEndpoints, d.bInterfaceClass, d.bInterfaceSubClass, d.bInterfaceProtocol, d.iInterface});
  append_extra(out, d.extra, d.extra_length);
  for (int i = 0; i < d.bNumEndpoints; ++i) append_endpoint(out, d.endpoint[i]);
}

}  // namespace

std::vector<std::uint8_t> configuration_bytes(const libusb_config_descriptor& c) {
  std::vector<std::uint8_t> out{
      LIBUSB_DT_CONFIG_SIZE, LIBUSB_DT_CONFIG, 0,         0, c.bNumInterfaces, c.bConfigurationValue,
      c.iConfiguration,      c.bmAttributes,   c.MaxPower};
  append_extra(out, c.extra, c.extra_length);
  for (int i = 0; i < c.bNumInterfaces; ++i) {
    const libusb_interface& interface = c.interface[i];
    for (int a = 0; a < interface.num_altsetting; ++a) append_interface(out, interface.altsetting[a]);
  }
  // libusb read at most the device's 16-bit wTotalLength, and this writes back no more than that.
  out[2] = static_cast<std::uint8_t>(out.size() & 0xff);
  out[3] = static_cast<std::uint8_t>((out.size() >> 8) & 0xff);
  return out;
}

}  // namespace respgate::usb
