// The libusb transport (drivers/usb/libusb_uvc_transport.hpp) on whatever machine runs the
// tests. With no USB bus (a container) open() must say plainly that the camera is not there and
// why, and every other call must be safe on a transport that was never opened. With a bus and no
// such camera, open() must still end in kNoDevice; the VID:PID asked for (ffff:fffe) is no
// vendor's.
#include <catch2/catch.hpp>

#include "drivers/usb/libusb_uvc_transport.hpp"
#include "drivers/usb/usb_context.hpp"

namespace respgate::usb {
namespace {

using Catch::Matchers::Contains;

struct NoListener : uvc::UvcStreamListener {
  void on_payload(std::span<const std::uint8_t>, std::int64_t) noexcept override { ++calls; }
  void on_transport_gap() noexcept override { ++calls; }
  void on_disconnect() noexcept override { ++calls; }
  int calls = 0;
};

uvc::UvcStreamRequest absent_camera() {
  uvc::UvcStreamRequest r;
  r.vendor_id = 0xffff;
  r.product_id = 0xfffe;
  r.serial = "NO-SUCH-SERIAL";
  r.format = uvc::UvcFrameFormat{848, 480, uvc::UvcPixelLayout::kDepthZ16};
  return r;
}

TEST_CASE("open() of an absent camera is kNoDevice with a message, never an exception", "[usb][any-machine]") {
  LibusbUvcTransport transport;
  uvc::UvcNegotiatedStream negotiated;
  uvc::UvcTransportResult r;
  REQUIRE_NOTHROW(r = transport.open(absent_camera(), negotiated));
  CHECK(r.status == uvc::UvcTransportStatus::kNoDevice);
  CHECK_THAT(r.message, Contains("device ffff:fffe with serial NO-SUCH-SERIAL not found"));
  if (!usb_bus_present()) CHECK_THAT(r.message, Contains("no USB bus on this machine"));
  CHECK(negotiated.max_payload_bytes == 0);  // untouched

  // A second attempt is the reopen a frame source makes: the same answer, nothing left open.
  REQUIRE_NOTHROW(r = transport.open(absent_camera(), negotiated));
  CHECK(r.status == uvc::UvcTransportStatus::kNoDevice);
  CHECK(transport.device_arrived() == 0);
}

TEST_CASE("start() without open() is refused; stop() and close() without open() are safe", "[usb][any-machine]") {
  LibusbUvcTransport transport;
  NoListener listener;
  const uvc::UvcTransportResult r = transport.start(listener);
  CHECK(r.status == uvc::UvcTransportStatus::kIoError);
  CHECK_THAT(r.message, Contains("start() without a successful open()"));
  transport.stop();
  transport.close();
  transport.stop();
  transport.close();
  CHECK(listener.calls == 0);
  CHECK(transport.device_arrived() == 0);  // never opened: no hot-plug callback registered
}

TEST_CASE("a failed open() leaves the transport closable and destructible", "[usb][any-machine]") {
  NoListener listener;
  {
    LibusbUvcTransport transport;
    uvc::UvcNegotiatedStream negotiated;
    CHECK_FALSE(transport.open(absent_camera(), negotiated).ok());
    CHECK_FALSE(transport.start(listener).ok());
    transport.stop();
    transport.close();
    INFO("hot-plug supported: " << transport.hotplug_supported());
  }
  CHECK(listener.calls == 0);
}

}  // namespace
}  // namespace respgate::usb
