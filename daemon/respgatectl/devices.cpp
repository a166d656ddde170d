// respgatectl devices [--json]
// Lists the USB video (UVC) devices attached to this machine and what each offers, as its
// descriptors say: the UVC version and device clock, every streaming interface with its formats
// (pixel format, frame sizes, frame rates) and the endpoints of its alternate settings. Needs no
// respgated and no DDS. Reading the serial number needs the device to be opened; without access
// (see systemd/60-respgate-camera.rules) the reason is printed instead.
// --json: the same as one JSON object (json_output.hpp, docs/tools.md).
// Exit status: 0 the bus was listed (with or without cameras), 2 this machine has no USB bus at
// all ("no USB bus on this machine: ...": no camera can be reached), 1 libusb failed on a machine
// that has one.
#include "command.hpp"
#include "devices_text.hpp"
#include "json_output.hpp"
#include "text.hpp"

#include <iostream>
#include <memory>
#include <string>

#include "daemon/common/exit_codes.hpp"
#include "drivers/usb/usb_context.hpp"

namespace respgate::ctl {

namespace {

int exit_status(const usb::UsbEnumeration& e) {
  switch (e.outcome) {
    case usb::UsbEnumerationOutcome::kListed: return exit_code::kSuccess;
    case usb::UsbEnumerationOutcome::kNoUsbBus: return exit_code::kNoAnswer;
    case usb::UsbEnumerationOutcome::kLibusbFailed: return exit_code::kRefused;
  }
  return exit_code::kRefused;
}

int run_devices(bool json) {
  const usb::UsbEnumeration e = usb::list_video_devices();
  if (json) {
    std::cout << devices_json(e).dump() << '\n';
    return exit_status(e);
  }
  switch (e.outcome) {
    case usb::UsbEnumerationOutcome::kNoUsbBus: std::cout << e.message << '\n'; return exit_status(e);
    case usb::UsbEnumerationOutcome::kLibusbFailed:
      std::cerr << "respgatectl devices: " << e.message << '\n';
      return exit_status(e);
    case usb::UsbEnumerationOutcome::kListed: break;
  }
  if (e.video_devices.empty()) {
    std::cout << strf("no USB video device attached (%zu USB devices seen)\n", e.usb_devices_seen);
    return exit_status(e);
  }
  for (const usb::UsbVideoDevice& d : e.video_devices) describe_video_device(std::cout, d);
  return exit_status(e);
}

}  // namespace

Command add_devices_command(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand("devices",
                                        "List attached USB video cameras and the formats, sizes, rates "
                                        "and endpoints each offers (no respgated needed)");
  auto json = std::make_shared<bool>(false);
  app->add_flag("--json", *json, "print the devices as one JSON object (fields: docs/tools.md)");
  app->footer(
      "Exit status: 0 listed (with or without cameras), 2 this machine has no USB bus at all, 1 libusb failed.");
  return {app, [json](const GlobalOptions&) { return run_devices(*json); }};
}

}  // namespace respgate::ctl
