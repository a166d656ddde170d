#pragma once
// UvcTransport over libusb (drivers/usb/uvc_transport.hpp): finds the camera by VID:PID and
// serial, takes its video interfaces from the kernel's uvcvideo driver, negotiates the stream
// (drivers/usb/uvc_probe_commit.hpp), and streams through a pool of transfers allocated at
// open() and resubmitted from their completion callback on a thread of the transport's own.
// docs/usb-camera.md describes the sequence, the pool's sizes and the hot-plug handling.
//
// Threads: open(), start(), stop(), close() and device_arrived() are called from one thread (the
// frame source's); the listener is called on the event thread only, between start() and stop().
// The completion and hot-plug callbacks allocate nothing, take no lock and log nothing. No
// exception leaves any member; every libusb failure is a UvcTransportResult naming the call and
// libusb's error. libusb is not exposed: callers include this header only.
#include <cstdint>
#include <memory>

#include "drivers/usb/uvc_transport.hpp"

namespace respgate::usb {

class LibusbUvcTransport final : public uvc::UvcTransport {
 public:
  LibusbUvcTransport();            // a libusb context of its own; a failure is reported by open()
  ~LibusbUvcTransport() override;  // stop() and close()
  LibusbUvcTransport(const LibusbUvcTransport&) = delete;
  LibusbUvcTransport& operator=(const LibusbUvcTransport&) = delete;

  uvc::UvcTransportResult open(const uvc::UvcStreamRequest& request, uvc::UvcNegotiatedStream& negotiated) override;
  uvc::UvcTransportResult start(uvc::UvcStreamListener& listener) override;
  void stop() noexcept override;
  void close() noexcept override;

  // Whether libusb reports hot-plug events on this platform (LIBUSB_CAP_HAS_HOTPLUG). Without
  // them a disconnect is seen by the transfers' status, and a reopen has to try open().
  [[nodiscard]] bool hotplug_supported() const noexcept;
  // How many devices with the last opened VID:PID arrived since that open() was first called
  // for it. A frame source that lost its camera reopens when this moves. While not streaming,
  // the call handles libusb's pending events (without waiting) so that arrivals are seen.
  [[nodiscard]] std::uint64_t device_arrived() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace respgate::usb
