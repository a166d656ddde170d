// libusb's descriptor tree written back into bytes (drivers/usb/usb_configuration_bytes.hpp):
// a tree built here as libusb would build it from a camera, turned into bytes and parsed, must
// give back every interface, class-specific descriptor and endpoint in the device's order.
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/usb/usb_configuration_bytes.hpp"
#include "drivers/usb/uvc_descriptors.hpp"

namespace respgate::usb {
namespace {

// UVC 1.1 VideoControl header, 12 MHz clock.
const std::vector<std::uint8_t> kControlHeader{13, 0x24, 0x01, 0x10, 0x01, 13, 0, 0x00, 0x1b, 0xb7, 0x00, 1, 1};
// Input header (1 format, endpoint 0x81, bControlSize 1, bmaControls(0)), a Z16 uncompressed
// format, one 640x480 frame at 30 Hz (interval 333333 = 0x051615).
const std::vector<std::uint8_t> kInputHeader{14, 0x24, 0x01, 1, 0, 0, 0x81, 0, 2, 0, 0, 0, 1, 0};
const std::vector<std::uint8_t> kZ16Format{27,   0x24, 0x04, 1,    1,    'Z',  '1',  '6',  ' ',
                                           0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00,
                                           0x38, 0x9b, 0x71, 16,   1,    0,    0,    0,    0};
const std::vector<std::uint8_t> kFrame640x480{30, 0x24, 0x05, 1,    0, 0x80, 0x02, 0xe0, 0x01, 0,
                                              0,  0,    1,    0,    0, 0,    2,    0,    0x60, 0x09,
                                              0,  0x15, 0x16, 0x05, 0, 1,    0x15, 0x16, 0x05, 0};
// SuperSpeed companion: burst 3, isochronous mult 1.
const std::vector<std::uint8_t> kCompanion{6, 0x30, 3, 1, 0, 0};

TEST_CASE("libusb's tree back into bytes: the parser reads the camera from it") {
  std::vector<std::uint8_t> streaming_class = kInputHeader;
  streaming_class.insert(streaming_class.end(), kZ16Format.begin(), kZ16Format.end());
  streaming_class.insert(streaming_class.end(), kFrame640x480.begin(), kFrame640x480.end());
  libusb_interface_descriptor control{};
  control.bInterfaceNumber = 0;
  control.bInterfaceClass = 0x0e;
  control.bInterfaceSubClass = 0x01;
  control.extra = kControlHeader.data();
  control.extra_length = static_cast<int>(kControlHeader.size());

  libusb_interface_descriptor streaming_idle{};
  streaming_idle.bInterfaceNumber = 1;
  streaming_idle.bInterfaceClass = 0x0e;
  streaming_idle.bInterfaceSubClass = 0x02;
  streaming_idle.extra = streaming_class.data();
  streaming_idle.extra_length = static_cast<int>(streaming_class.size());

  libusb_endpoint_descriptor iso{};
  iso.bEndpointAddress = 0x81;
  iso.bmAttributes = 0x05;
  iso.wMaxPacketSize = 1024;
  iso.extra = kCompanion.data();
  iso.extra_length = static_cast<int>(kCompanion.size());
  libusb_interface_descriptor streaming_active = streaming_idle;
  streaming_active.bAlternateSetting = 1;
  streaming_active.bNumEndpoints = 1;
  streaming_active.endpoint = &iso;
  streaming_active.extra = nullptr;
  streaming_active.extra_length = 0;

  const libusb_interface_descriptor streaming_settings[] = {streaming_idle, streaming_active};
  const libusb_interface interfaces[] = {{&control, 1}, {streaming_settings, 2}};
  libusb_config_descriptor configuration{};
  configuration.bNumInterfaces = 2;
  configuration.interface = interfaces;

  const std::vector<std::uint8_t> bytes = configuration_bytes(configuration);
  CHECK(bytes.size() == 9 + 9 + kControlHeader.size() + 9 + streaming_class.size() + 9 + 7 + kCompanion.size());
  CHECK((bytes[2] | bytes[3] << 8) == static_cast<int>(bytes.size()));

  const uvc::UvcDeviceDescriptors d = uvc::parse_uvc_descriptors(bytes);
  REQUIRE(d.status == uvc::UvcDescriptorStatus::kOk);
  CHECK(d.control_interfaces.at(0).clock_frequency_hz == 12'000'000);
  const uvc::UvcStreamingInterface& s = d.streaming_interfaces.at(0);
  CHECK(s.formats.at(0).pixel_code == uvc::UvcPixelCode::kZ16);
  CHECK(s.formats.at(0).frames.at(0).width_px == 640);
  CHECK(s.formats.at(0).frames.at(0).rates_hz().at(0) == Approx(30.0));
  REQUIRE(s.alternate_settings.size() == 2);
  const uvc::UvcEndpoint& e = s.alternate_settings[1].endpoints.at(0);
  CHECK(e.superspeed_max_burst == 3);
  CHECK(e.superspeed_iso_mult == 1);
  CHECK(e.bytes_per_service_interval() == 1024 * 4 * 2);
}

}  // namespace
}  // namespace respgate::usb
