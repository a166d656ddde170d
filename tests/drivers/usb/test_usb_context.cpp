// The libusb edge (drivers/usb/usb_context.hpp) on whatever machine runs the tests. On one with
// no USB bus (a container: no /sys/bus/usb, no /dev/bus/usb) libusb_init succeeds and lists no
// device; the listing must say plainly that there is no bus and what libusb said. On one with a
// bus the listing must work, with or without cameras attached: the test holds on both.
#include <catch2/catch.hpp>

#include "drivers/usb/usb_context.hpp"

namespace respgate::usb {
namespace {

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

TEST_CASE("listing video devices ends in a listing or a plain no-bus message, never an exception",
          "[usb][any-machine]") {
  UsbEnumeration e;
  REQUIRE_NOTHROW(e = list_video_devices());
  if (!usb_bus_present()) {
    CHECK(e.outcome == UsbEnumerationOutcome::kNoUsbBus);
    CHECK_THAT(e.message, StartsWith("no USB bus on this machine: "));
    CHECK_THAT(e.message, Contains("libusb"));  // what libusb said: init failed, or 0 devices listed
    CHECK(e.video_devices.empty());
    CHECK(e.usb_devices_seen == 0);
  } else {
    CHECK(e.outcome != UsbEnumerationOutcome::kNoUsbBus);
    if (e.outcome == UsbEnumerationOutcome::kLibusbFailed) CHECK_THAT(e.message, Contains("libusb"));
    CHECK(e.video_devices.size() <= e.usb_devices_seen);
  }
}

TEST_CASE("a context can be made, moved and destroyed without a bus", "[usb][any-machine]") {
  UsbContext first;
  if (!first.ok()) CHECK_THAT(first.init_error(), StartsWith("libusb_init: "));
  UsbContext second(std::move(first));
  CHECK_FALSE(first.ok());  // NOLINT(bugprone-use-after-move): the moved-from context owns nothing
  UsbContext third;
  third = std::move(second);
  CHECK_NOTHROW(third.list_video_devices());
}

}  // namespace
}  // namespace respgate::usb
