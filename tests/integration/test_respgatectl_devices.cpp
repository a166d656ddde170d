// `respgatectl devices` (daemon/respgatectl/devices.cpp): run here, on whatever machine runs
// the tests, it must say plainly that there is no USB bus when there is none (exit 2: no camera
// can be reached), and list otherwise (exit 0). Its text for one camera is checked on a real camera's descriptors (the
// RealSense D421 dump of tests/drivers/usb/descriptors/).
#include <sys/wait.h>

#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "daemon/respgatectl/devices_text.hpp"
#include "drivers/usb/usb_context.hpp"

#include "tests/drivers/usb/lsusb_descriptor_text.hpp"
#include "tests/integration/daemon_process.hpp"

namespace respgate {
namespace {

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

struct CommandResult {
  int exit_code = -1;
  std::string output;
};

CommandResult run_devices_command() {
  const std::string out_path = test::temp_path("devices.out");
  const int status = std::system((test::respgatectl_path() + " devices >" + out_path + " 2>&1").c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = test::read_file(out_path);
  std::remove(out_path.c_str());
  return r;
}

TEST_CASE("respgatectl devices says there is no USB bus where there is none, else lists", "[usb][any-machine]") {
  const CommandResult r = run_devices_command();
  if (!usb::usb_bus_present()) {
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, StartsWith("no USB bus on this machine: "));
    CHECK_THAT(r.output, Contains("libusb"));
  } else {
    CHECK(r.exit_code != 2);
    CHECK_FALSE(r.output.empty());
  }
}

TEST_CASE("respgatectl devices' text for the D421: clock, Z16 sizes with rates, the bulk endpoint") {
  const auto rebuilt =
      uvc::test::rebuild_configuration_from_lsusb(uvc::test::read_descriptor_dump("realsense_d421_depth.lsusb.txt"));
  usb::UsbVideoDevice device;
  device.vendor_id = 0x8086;  // the dump's idVendor and idProduct
  device.product_id = 0x1155;
  device.serial_unavailable = "cannot open the device: LIBUSB_ERROR_ACCESS";
  device.descriptors = uvc::parse_uvc_descriptors(rebuilt.bytes);
  std::ostringstream text;
  ctl::describe_video_device(text, device);
  const std::string s = text.str();
  CHECK_THAT(s, StartsWith("8086:1155"));
  CHECK_THAT(s, Contains("serial unavailable: cannot open the device: LIBUSB_ERROR_ACCESS"));
  CHECK_THAT(s, Contains("UVC 1.50, device clock 48000000 Hz"));
  CHECK_THAT(s, Contains("format 1: Z16 (frame-based, 16 bits per pixel)"));
  CHECK_THAT(s, Contains("848x480  90 60 30 15 6 Hz"));
  CHECK_THAT(s, Contains("format 2: unknown {00000050-0000-0010-8000-00aa00389b71}"));
  CHECK_THAT(s, Contains("alternate setting 0: endpoint 0x82 bulk, 1024 bytes a packet x16 burst"));
  CHECK_THAT(s, !Contains("refused"));
}

}  // namespace
}  // namespace respgate
