// respgatectl devices
// Lists the USB video (UVC) devices attached to this machine and what each offers, as its
// descriptors say: the UVC version and device clock, every streaming interface with its formats
// (pixel format, frame sizes, frame rates) and the endpoints of its alternate settings. Needs no
// respgated and no DDS. Reading the serial number needs the device to be opened; without access
// (see systemd/60-respgate-camera.rules) the reason is printed instead.
// Exit codes: 0 the bus was listed (with or without cameras), 1 this machine has no USB bus at all
// ("no USB bus on this machine: ..."), 2 libusb failed on a machine that has one.
#include "command.hpp"
#include "devices_text.hpp"
#include "text.hpp"

#include <iostream>
#include <string>

#include "drivers/usb/usb_context.hpp"

namespace respgate::ctl {

namespace {

constexpr int kExitListed = 0;
constexpr int kExitNoUsbBus = 1;
constexpr int kExitLibusbFailed = 2;

int run_devices() {
  const usb::UsbEnumeration e = usb::list_video_devices();
  switch (e.outcome) {
    case usb::UsbEnumerationOutcome::kNoUsbBus: std::cout << e.message << '\n'; return kExitNoUsbBus;
    case usb::UsbEnumerationOutcome::kLibusbFailed:
      std::cerr << "respgatectl devices: " << e.message << '\n';
      return kExitLibusbFailed;
    case usb::UsbEnumerationOutcome::kListed: break;
  }
  if (e.video_devices.empty()) {
    std::cout << strf("no USB video device attached (%zu USB devices seen)\n", e.usb_devices_seen);
    return kExitListed;
  }
  for (const usb::UsbVideoDevice& d : e.video_devices) describe_video_device(std::cout, d);
  return kExitListed;
}

}  // namespace

Command add_devices_command(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand("devices",
                                        "List attached USB video cameras and the formats, sizes, rates "
                                        "and endpoints each offers (no respgated needed)");
  app->footer("Exit codes: 0 listed (with or without cameras), 1 this machine has no USB bus at all, 2 libusb failed.");
  return {app, [](const GlobalOptions&) { return run_devices(); }};
}

}  // namespace respgate::ctl
