// See the header and docs/usb-camera.md. The order of open(): find the device, open it, take its
// VideoControl and VideoStreaming interfaces from the kernel driver and claim them, negotiate,
// choose the alternate setting, allocate the transfers. Any failure undoes what was done before
// it (close_device()), so a failed open() leaves nothing claimed or detached.
#include "drivers/usb/libusb_uvc_transport.hpp"

#include <libusb-1.0/libusb.h>

#include <sys/time.h>

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <new>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "drivers/clock.hpp"
#include "drivers/usb/usb_context.hpp"
#include "drivers/usb/uvc_probe_commit.hpp"

namespace respgate::usb {

using uvc::UvcNegotiatedStream;
using uvc::UvcStreamListener;
using uvc::UvcStreamRequest;
using uvc::UvcTransportResult;
using uvc::UvcTransportStatus;

// uvc_probe_commit.hpp names libusb's errors without including libusb.
static_assert(uvc::kUvcChannelErrorIo == LIBUSB_ERROR_IO);
static_assert(uvc::kUvcChannelErrorNoDevice == LIBUSB_ERROR_NO_DEVICE);
static_assert(uvc::kUvcChannelErrorTimeout == LIBUSB_ERROR_TIMEOUT);
static_assert(uvc::kUvcChannelErrorPipe == LIBUSB_ERROR_PIPE);

namespace {

// The pool. Isochronous: 5 transfers of 32 packets, as the kernel's uvcvideo has it (UVC_URBS,
// UVC_MAX_PACKETS): 32 service intervals of 125 us are 4 ms a transfer, 20 ms in flight, so
// the event thread may be late by 16 ms before the device has no buffer to fill. Bulk: each
// transfer takes one payload of dwMaxPayloadTransferSize; with 8, the event thread may be 7
// payloads late before the device has no buffer to fill. The 125 us assumes bInterval 1, which
// the descriptor parser does not read.
constexpr std::size_t kIsochronousTransfers = 5;
constexpr int kIsochronousPacketsPerTransfer = 32;
constexpr std::size_t kBulkTransfers = 8;
// A bound on what the device may make the transport allocate per bulk transfer: a 1280x720
// 32-bit frame is 3.7 MB; anything far beyond a frame is a broken answer.
constexpr std::uint32_t kMaxBulkPayloadBytes = 32u << 20;
// The event thread waits at most this long in libusb, so that a stop request is seen even if
// libusb_interrupt_event_handler's wake-up were missed.
constexpr long kEventWaitUs = 100'000;
// How long stop() waits for cancelled transfers to come back before it gives them up.
constexpr std::int64_t kCancelWaitNs = 2'000'000'000;
// Streaming transfers have no timeout: a bulk transfer that timed out in the middle of a payload
// would lose its bytes; a camera that stops sending is noticed by the frame source's deadline.
constexpr unsigned kStreamTimeoutMs = 0;

std::string libusb_text(int code) { return std::string(libusb_error_name(code)) + " (" + libusb_strerror(code) + ")"; }

std::string usb_id_text(std::uint16_t vendor_id, std::uint16_t product_id) {
  char text[16];
  std::snprintf(text, sizeof text, "%04x:%04x", vendor_id, product_id);
  return text;
}

UvcTransportResult result(UvcTransportStatus status, std::string message) {
  return UvcTransportResult{status, std::move(message)};
}

// A libusb failure as a status: the device gone, permission, busy, or anything else.
UvcTransportResult libusb_failed(const std::string& what, int code) {
  const std::string text = what + ": " + libusb_text(code);
  switch (code) {
    case LIBUSB_ERROR_NO_DEVICE: return result(UvcTransportStatus::kNoDevice, text + " (the device went away)");
    case LIBUSB_ERROR_ACCESS: return result(UvcTransportStatus::kAccessDenied, text);
    case LIBUSB_ERROR_BUSY: return result(UvcTransportStatus::kBusy, text);
    default: return result(UvcTransportStatus::kIoError, text);
  }
}

std::string access_hint(const std::string& usb_id) {
  return "this user may not write the camera's /dev/bus/usb node: install systemd/60-respgate-camera.rules with "
         "the camera's id (-DRESPGATE_CAMERA_USB_ID=" +
         usb_id + ", see systemd/README.md) and run as a member of group respgate-camera";
}

class LibusbControlChannel final : public uvc::UvcControlChannel {
 public:
  explicit LibusbControlChannel(libusb_device_handle* handle) : handle_(handle) {}
  int control_transfer(std::uint8_t request_type, std::uint8_t request, std::uint16_t value, std::uint16_t index,
                       std::span<std::uint8_t> data, unsigned timeout_ms) override {
    return libusb_control_transfer(handle_, request_type, request, value, index, data.data(),
                                   static_cast<std::uint16_t>(data.size()), timeout_ms);
  }

 private:
  libusb_device_handle* handle_;
};

struct Transfer {
  libusb_transfer* transfer = nullptr;
  std::vector<unsigned char> buffer;
};

}  // namespace

struct LibusbUvcTransport::Impl {
  UsbContext context;  // first: destroyed last, after everything that uses it

  // The open device.
  libusb_device_handle* handle = nullptr;
  std::string usb_id;
  std::uint8_t control_interface = 0;
  std::uint8_t streaming_interface = 0;
  bool control_claimed = false;
  bool streaming_claimed = false;
  bool control_detached = false;
  bool streaming_detached = false;
  uvc::UvcEndpointChoice endpoint;
  std::vector<Transfer> transfers;

  // Streaming. The listener, disconnect_reported and gave_up_on_transfers are touched by the
  // event thread only while it runs (start() before creating it, stop() after joining it).
  UvcStreamListener* listener = nullptr;
  std::atomic<bool> stopping{false};
  std::atomic<bool> streaming{false};
  std::atomic<int> in_flight{0};
  bool disconnect_reported = false;
  bool gave_up_on_transfers = false;
  std::jthread event_thread;

  // Hot-plug.
  bool hotplug_registered = false;
  libusb_hotplug_callback_handle hotplug_handle{};
  std::uint16_t hotplug_vendor_id = 0;
  std::uint16_t hotplug_product_id = 0;
  std::atomic<std::uint64_t> arrivals{0};

  ~Impl() {
    close_device();
    unregister_hotplug();
  }

  [[nodiscard]] bool hotplug_supported() const {
    return context.ok() && libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0;
  }

  void unregister_hotplug() {
    if (!hotplug_registered) return;
    libusb_hotplug_deregister_callback(context.get(), hotplug_handle);
    hotplug_registered = false;
  }

  // Registration failing is no reason to refuse the camera: the transfers' status still tells
  // a disconnect, and a reopen still works by trying open().
  void register_hotplug(std::uint16_t vendor_id, std::uint16_t product_id) {
    if (!hotplug_supported()) return;
    if (hotplug_registered && hotplug_vendor_id == vendor_id && hotplug_product_id == product_id) return;
    unregister_hotplug();
    const int r = libusb_hotplug_register_callback(
        context.get(), LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED | LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT, LIBUSB_HOTPLUG_NO_FLAGS,
        vendor_id, product_id, LIBUSB_HOTPLUG_MATCH_ANY, &Impl::on_hotplug, this, &hotplug_handle);
    if (r != LIBUSB_SUCCESS) return;
    hotplug_registered = true;
    hotplug_vendor_id = vendor_id;
    hotplug_product_id = product_id;
    arrivals.store(0);
  }

  // --- the callback path: no allocation, no lock, no log ---

  void report_disconnect() noexcept {
    if (disconnect_reported || listener == nullptr) return;
    disconnect_reported = true;
    listener->on_disconnect();
  }

  [[nodiscard]] bool delivering() const noexcept { return !stopping.load() && !disconnect_reported; }

  static int LIBUSB_CALL on_hotplug(libusb_context*, libusb_device* device, libusb_hotplug_event event,
                                    void* user_data) {
    Impl& self = *static_cast<Impl*>(user_data);
    if (event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED) {
      self.arrivals.fetch_add(1);
    } else if (event == LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT) {
      // Another camera of the same VID:PID leaving is not ours leaving.
      if (self.streaming.load() && self.handle != nullptr && device == libusb_get_device(self.handle)) {
        self.report_disconnect();
      }
    }
    return 0;  // stay registered
  }

  static void LIBUSB_CALL on_transfer(libusb_transfer* t) { static_cast<Impl*>(t->user_data)->transfer_done(t); }

  void transfer_done(libusb_transfer* t) noexcept {
    // One time for the whole transfer: its packets were received over its last few ms, but the
    // host learns of them only now.
    const std::int64_t now_ns = monotonic_ns();
    bool resubmit = !stopping.load();
    switch (t->status) {
      case LIBUSB_TRANSFER_COMPLETED:
        if (delivering()) deliver(t, now_ns);
        break;
      case LIBUSB_TRANSFER_CANCELLED: resubmit = false; break;
      case LIBUSB_TRANSFER_NO_DEVICE:
        resubmit = false;
        report_disconnect();
        break;
      case LIBUSB_TRANSFER_ERROR:
      case LIBUSB_TRANSFER_TIMED_OUT:
      case LIBUSB_TRANSFER_STALL:
      case LIBUSB_TRANSFER_OVERFLOW:
      default:
        if (delivering()) listener->on_transport_gap();
        break;
    }
    if (resubmit && !disconnect_reported) {
      const int r = libusb_submit_transfer(t);
      if (r == LIBUSB_SUCCESS) {
        // stop() may have cancelled every transfer between the check above and this submit.
        if (stopping.load()) libusb_cancel_transfer(t);
        return;
      }
      if (r == LIBUSB_ERROR_NO_DEVICE) {
        report_disconnect();
      } else if (delivering()) {
        listener->on_transport_gap();
      }
    }
    // With no transfer left in flight nothing more can arrive: to the listener, the device is gone.
    if (in_flight.fetch_sub(1) == 1 && !stopping.load()) report_disconnect();
  }

  void deliver(libusb_transfer* t, std::int64_t now_ns) noexcept {
    if (t->type != LIBUSB_TRANSFER_TYPE_ISOCHRONOUS) {
      listener->on_payload(std::span<const std::uint8_t>(t->buffer, static_cast<std::size_t>(t->actual_length)),
                           now_ns);
      return;
    }
    for (int i = 0; i < t->num_iso_packets; ++i) {
      const libusb_iso_packet_descriptor& packet = t->iso_packet_desc[i];
      if (packet.status != LIBUSB_TRANSFER_COMPLETED) {
        listener->on_transport_gap();
        continue;
      }
      // Every packet has the same length: the buffer of packet i starts at i x that length.
      const unsigned char* data = libusb_get_iso_packet_buffer_simple(t, static_cast<unsigned>(i));
      listener->on_payload(std::span<const std::uint8_t>(data, packet.actual_length), now_ns);
    }
  }

  // --- the event thread ---

  void run_events(const std::stop_token& stop) noexcept {
    std::optional<std::int64_t> give_up_at_ns;
    while (true) {
      if (stop.stop_requested()) {
        if (in_flight.load() == 0) break;
        const std::int64_t now_ns = monotonic_ns();
        if (!give_up_at_ns) give_up_at_ns = now_ns + kCancelWaitNs;
        if (now_ns > *give_up_at_ns) {
          gave_up_on_transfers = true;
          break;
        }
      }
      timeval wait{0, kEventWaitUs};
      const int r = libusb_handle_events_timeout_completed(context.get(), &wait, nullptr);
      // INTERRUPTED is the wake-up of stop(); another error would return at once every time.
      if (r != LIBUSB_SUCCESS && r != LIBUSB_ERROR_INTERRUPTED && r != LIBUSB_ERROR_TIMEOUT) {
        sleep_for_ns(1'000'000);
      }
    }
  }

  // Cancels every transfer and lets the event thread run until each has come back (or the
  // wait is over), then joins it. With no event thread (a failed start()), the calling thread
  // handles the events itself.
  void drain() noexcept {
    stopping.store(true);
    for (Transfer& t : transfers) libusb_cancel_transfer(t.transfer);  // NOT_FOUND: not in flight
    if (event_thread.joinable()) {
      event_thread.request_stop();
      libusb_interrupt_event_handler(context.get());
      event_thread.join();
      event_thread = std::jthread();
    } else {
      std::stop_source stopped;
      stopped.request_stop();
      run_events(stopped.get_token());
    }
  }

  // --- opening and closing ---

  UvcTransportResult detach_and_claim(std::uint8_t interface, bool& detached, bool& claimed) {
    const std::string which = "interface " + std::to_string(interface) + " of " + usb_id;
    const int active = libusb_kernel_driver_active(handle, interface);
    if (active == 1) {
      const int r = libusb_detach_kernel_driver(handle, interface);
      if (r == LIBUSB_ERROR_ACCESS) {
        return result(UvcTransportStatus::kAccessDenied, "libusb_detach_kernel_driver (uvcvideo) from " + which + ": " +
                                                             libusb_text(r) + "; " + access_hint(usb_id));
      }
      // NOT_FOUND: the driver let go between the two calls.
      if (r != LIBUSB_SUCCESS && r != LIBUSB_ERROR_NOT_FOUND) {
        return libusb_failed("libusb_detach_kernel_driver (uvcvideo) from " + which, r);
      }
      detached = r == LIBUSB_SUCCESS;
    } else if (active < 0 && active != LIBUSB_ERROR_NOT_SUPPORTED) {
      return libusb_failed("libusb_kernel_driver_active on " + which, active);
    }
    const int r = libusb_claim_interface(handle, interface);
    if (r == LIBUSB_ERROR_BUSY) {
      return result(UvcTransportStatus::kBusy, "libusb_claim_interface " + which + ": " + libusb_text(r) +
                                                   ": another program (another respgated, a libusb tool) or a "
                                                   "kernel driver holds it");
    }
    if (r != LIBUSB_SUCCESS) return libusb_failed("libusb_claim_interface " + which, r);
    claimed = true;
    return {};
  }

  void release(std::uint8_t interface, bool& detached, bool& claimed) noexcept {
    if (claimed) libusb_release_interface(handle, interface);  // fails only if the device is gone
    claimed = false;
    // Give the camera back to uvcvideo, as it was before open().
    if (detached) libusb_attach_kernel_driver(handle, interface);
    detached = false;
  }

  void free_transfers() noexcept {
    if (gave_up_on_transfers) {
      // Transfers that never came back from their cancellation may still be written into by the
      // kernel: freeing them could corrupt memory. Leaking them (a few MB at most) cannot.
      static_cast<void>(new (std::nothrow) std::vector<Transfer>(std::move(transfers)));
      gave_up_on_transfers = false;
    } else {
      for (Transfer& t : transfers) libusb_free_transfer(t.transfer);
    }
    transfers.clear();
  }

  void close_device() noexcept {
    if (streaming.load() || event_thread.joinable()) stop_streaming();
    free_transfers();
    if (handle == nullptr) return;
    release(streaming_interface, streaming_detached, streaming_claimed);
    release(control_interface, control_detached, control_claimed);
    libusb_close(handle);
    handle = nullptr;
  }

  void stop_streaming() noexcept {
    if (!event_thread.joinable()) return;
    drain();
    streaming.store(false);
    listener = nullptr;
    if (handle == nullptr) return;
    // Stop the device sending: the zero-bandwidth setting for isochronous, as uvcvideo does; a
    // bulk endpoint is cleared of any halt so that the next start finds it ready. Failures here
    // mean the device is gone, which close() and the next open() see.
    if (endpoint.isochronous) {
      libusb_set_interface_alt_setting(handle, streaming_interface, 0);
    } else {
      libusb_clear_halt(handle, endpoint.endpoint.address);
    }
  }

  UvcTransportResult allocate_transfers(std::uint32_t max_payload_bytes) {
    const bool iso = endpoint.isochronous;
    const std::size_t count = iso ? kIsochronousTransfers : kBulkTransfers;
    const std::size_t packet_bytes = endpoint.bytes_per_service_interval;
    const std::size_t buffer_bytes = iso ? packet_bytes * kIsochronousPacketsPerTransfer : max_payload_bytes;
    transfers.resize(count);
    for (Transfer& t : transfers) {
      t.transfer = libusb_alloc_transfer(iso ? kIsochronousPacketsPerTransfer : 0);
      if (t.transfer == nullptr) {
        return result(UvcTransportStatus::kIoError, "libusb_alloc_transfer: out of memory");
      }
      t.buffer.assign(buffer_bytes, 0);
      if (iso) {
        libusb_fill_iso_transfer(t.transfer, handle, endpoint.endpoint.address, t.buffer.data(),
                                 static_cast<int>(buffer_bytes), kIsochronousPacketsPerTransfer, &Impl::on_transfer,
                                 this, kStreamTimeoutMs);
        libusb_set_iso_packet_lengths(t.transfer, static_cast<unsigned>(packet_bytes));
      } else {
        libusb_fill_bulk_transfer(t.transfer, handle, endpoint.endpoint.address, t.buffer.data(),
                                  static_cast<int>(buffer_bytes), &Impl::on_transfer, this, kStreamTimeoutMs);
      }
    }
    return {};
  }

  UvcTransportResult open_device(const UvcStreamRequest& request, UvcNegotiatedStream& negotiated);
  UvcTransportResult start_streaming(UvcStreamListener& l);
};

UvcTransportResult LibusbUvcTransport::Impl::open_device(const UvcStreamRequest& request,
                                                         UvcNegotiatedStream& negotiated) {
  usb_id = usb_id_text(request.vendor_id, request.product_id);
  const std::string wanted = "device " + usb_id + (request.serial.empty() ? "" : " with serial " + request.serial);
  if (!context.ok()) {
    if (!usb_bus_present()) {
      return result(UvcTransportStatus::kNoDevice,
                    wanted + " not found: no USB bus on this machine, and " + context.init_error());
    }
    return result(UvcTransportStatus::kIoError, context.init_error());
  }
  // Before the listing, so that a camera plugged in after it is counted.
  register_hotplug(request.vendor_id, request.product_id);

  const UsbEnumeration listing = context.list_video_devices();
  if (listing.outcome == UsbEnumerationOutcome::kNoUsbBus) {
    return result(UvcTransportStatus::kNoDevice, wanted + " not found: " + listing.message);
  }
  if (listing.outcome == UsbEnumerationOutcome::kLibusbFailed) {
    return result(UvcTransportStatus::kIoError, wanted + " not looked for: " + listing.message);
  }
  const UsbVideoDevice* found = nullptr;
  std::string unreadable_serials;
  std::size_t same_id = 0;
  for (const UsbVideoDevice& d : listing.video_devices) {
    if (d.vendor_id != request.vendor_id || d.product_id != request.product_id) continue;
    ++same_id;
    if (request.serial.empty() || d.serial == request.serial) {
      found = &d;
      break;
    }
    if (!d.serial_unavailable.empty()) {
      unreadable_serials += "; bus " + std::to_string(d.bus_number) + " address " + std::to_string(d.device_address) +
                            ": " + d.serial_unavailable;
    }
  }
  if (found == nullptr) {
    if (unreadable_serials.find("LIBUSB_ERROR_ACCESS") != std::string::npos) {
      return result(UvcTransportStatus::kAccessDenied, wanted + ": the serial of a " + usb_id + " could not be read" +
                                                           unreadable_serials + "; " + access_hint(usb_id));
    }
    return result(UvcTransportStatus::kNoDevice,
                  wanted + " not found: " + std::to_string(same_id) + " device(s) " + usb_id + " among " +
                      std::to_string(listing.video_devices.size()) + " USB video device(s) and " +
                      std::to_string(listing.usb_devices_seen) + " USB device(s) seen" + unreadable_serials);
  }
  if (!found->configuration_error.empty()) {
    return result(UvcTransportStatus::kIoError, wanted + ": " + found->configuration_error);
  }
  const uvc::UvcDeviceDescriptors& descriptors = found->descriptors;
  if (!descriptors.ok()) {
    return result(UvcTransportStatus::kNotSupported,
                  wanted + ": its descriptors cannot be read: " + std::string(uvc::to_string(descriptors.status)) +
                      " at byte " + std::to_string(descriptors.error_offset_bytes));
  }
  if (descriptors.control_interfaces.empty() || descriptors.streaming_interfaces.empty()) {
    return result(UvcTransportStatus::kNotSupported, wanted + " has no VideoControl or no VideoStreaming interface");
  }
  const uvc::UvcControlInterface& control = descriptors.control_interfaces.front();

  // The first streaming interface that offers the stream (a RealSense has depth, infrared and
  // colour interfaces; only depth carries Z16).
  const uvc::UvcStreamingInterface* stream = nullptr;
  uvc::UvcStreamSelection selection;
  std::string refusals;
  for (const uvc::UvcStreamingInterface& s : descriptors.streaming_interfaces) {
    selection = uvc::select_uvc_stream(s, request.format, request.frame_interval_100ns,
                                       request.format_guid ? &*request.format_guid : nullptr);
    if (selection.ok()) {
      stream = &s;
      break;
    }
    refusals += (refusals.empty() ? "" : "; ") + selection.message;
  }
  if (stream == nullptr) return result(UvcTransportStatus::kNotSupported, wanted + ": " + refusals);

  // The libusb device of the listed one: the listing gives bus and address, not libusb's object.
  libusb_device** list = nullptr;
  const ssize_t count = libusb_get_device_list(context.get(), &list);
  if (count < 0) return libusb_failed("libusb_get_device_list", static_cast<int>(count));
  libusb_device* device = nullptr;
  for (ssize_t i = 0; i < count; ++i) {
    if (libusb_get_bus_number(list[i]) == found->bus_number &&
        libusb_get_device_address(list[i]) == found->device_address) {
      device = list[i];
    }
  }
  int opened = LIBUSB_ERROR_NO_DEVICE;
  if (device != nullptr) opened = libusb_open(device, &handle);
  libusb_free_device_list(list, /*unref_devices=*/1);  // the handle keeps its own reference
  const std::string where = wanted + " (bus " + std::to_string(found->bus_number) + ", address " +
                            std::to_string(found->device_address) + ")";
  if (opened != LIBUSB_SUCCESS) {
    handle = nullptr;
    if (opened == LIBUSB_ERROR_ACCESS) {
      return result(UvcTransportStatus::kAccessDenied,
                    "libusb_open " + where + ": " + libusb_text(opened) + "; " + access_hint(usb_id));
    }
    return libusb_failed("libusb_open " + where, opened);
  }

  control_interface = control.interface_number;
  streaming_interface = stream->interface_number;
  if (UvcTransportResult r = detach_and_claim(control_interface, control_detached, control_claimed); !r.ok()) return r;
  if (UvcTransportResult r = detach_and_claim(streaming_interface, streaming_detached, streaming_claimed); !r.ok()) {
    return r;
  }

  LibusbControlChannel channel(handle);
  const uvc::UvcNegotiation n = uvc::negotiate_uvc_stream(channel, streaming_interface, control.uvc_version_bcd,
                                                          selection, request.format.frame_bytes());
  if (!n.ok()) return result(n.status, where + ": " + n.message);
  const std::uint32_t max_payload_bytes = n.committed.max_payload_transfer_bytes;

  endpoint = uvc::choose_uvc_alternate_setting(*stream, max_payload_bytes);
  if (!endpoint.ok()) return result(endpoint.status, where + ": " + endpoint.message);
  if (!endpoint.isochronous && max_payload_bytes > kMaxBulkPayloadBytes) {
    return result(UvcTransportStatus::kNegotiationFailed,
                  where + ": the device answered dwMaxPayloadTransferSize " + std::to_string(max_payload_bytes) +
                      " bytes, more than the " + std::to_string(kMaxBulkPayloadBytes) + " a bulk transfer may take");
  }
  if (UvcTransportResult r = allocate_transfers(max_payload_bytes); !r.ok()) return r;

  negotiated.format = request.format;
  negotiated.frame_interval_100ns = n.committed.frame_interval_100ns;
  negotiated.max_payload_bytes = max_payload_bytes;
  negotiated.max_frame_bytes = n.committed.max_video_frame_bytes;
  // The VideoControl header's clock, as the kernel's uvcvideo uses for PTS and SCR; the probe's
  // (UVC 1.1 and later) only where the header gives none.
  negotiated.clock_frequency_hz =
      control.clock_frequency_hz != 0 ? control.clock_frequency_hz : n.committed.clock_frequency_hz;
  negotiated.isochronous = endpoint.isochronous;
  return {};
}

UvcTransportResult LibusbUvcTransport::Impl::start_streaming(UvcStreamListener& l) {
  if (handle == nullptr) return result(UvcTransportStatus::kIoError, "start() without a successful open()");
  if (event_thread.joinable()) return result(UvcTransportStatus::kIoError, "start() while already streaming");
  if (endpoint.isochronous) {
    const int r = libusb_set_interface_alt_setting(handle, streaming_interface, endpoint.alternate_setting);
    if (r != LIBUSB_SUCCESS) {
      return libusb_failed("libusb_set_interface_alt_setting (interface " + std::to_string(streaming_interface) +
                               ", alternate setting " + std::to_string(endpoint.alternate_setting) + ") of " + usb_id,
                           r);
    }
  }
  listener = &l;
  stopping.store(false);
  disconnect_reported = false;
  gave_up_on_transfers = false;
  in_flight.store(0);
  for (std::size_t i = 0; i < transfers.size(); ++i) {
    in_flight.fetch_add(1);
    const int r = libusb_submit_transfer(transfers[i].transfer);
    if (r != LIBUSB_SUCCESS) {
      in_flight.fetch_sub(1);
      // No payload of the few submitted may reach the listener: drain() stops delivery first.
      drain();
      listener = nullptr;
      if (endpoint.isochronous) libusb_set_interface_alt_setting(handle, streaming_interface, 0);
      return libusb_failed("libusb_submit_transfer (" + std::to_string(i + 1) + " of " +
                               std::to_string(transfers.size()) + ", endpoint " +
                               std::to_string(endpoint.endpoint.address) + ") of " + usb_id,
                           r);
    }
  }
  streaming.store(true);
  event_thread = std::jthread([this](std::stop_token st) { run_events(st); });
  return {};
}

LibusbUvcTransport::LibusbUvcTransport() : impl_(std::make_unique<Impl>()) {}

LibusbUvcTransport::~LibusbUvcTransport() = default;  // Impl's destructor stops and closes

UvcTransportResult LibusbUvcTransport::open(const UvcStreamRequest& request, UvcNegotiatedStream& negotiated) {
  if (impl_->handle != nullptr) return result(UvcTransportStatus::kIoError, "open() while open: close() first");
  try {
    UvcTransportResult r = impl_->open_device(request, negotiated);
    if (!r.ok()) impl_->close_device();
    return r;
  } catch (const std::exception& e) {  // std::bad_alloc from the messages or the buffers
    impl_->close_device();
    return result(UvcTransportStatus::kIoError, std::string("open() failed: ") + e.what());
  }
}

UvcTransportResult LibusbUvcTransport::start(UvcStreamListener& listener) {
  try {
    return impl_->start_streaming(listener);
  } catch (const std::exception& e) {  // std::system_error from the thread, std::bad_alloc
    impl_->stop_streaming();
    return result(UvcTransportStatus::kIoError, std::string("start() failed: ") + e.what());
  }
}

void LibusbUvcTransport::stop() noexcept { impl_->stop_streaming(); }

void LibusbUvcTransport::close() noexcept { impl_->close_device(); }

bool LibusbUvcTransport::hotplug_supported() const noexcept { return impl_->hotplug_supported(); }

std::uint64_t LibusbUvcTransport::device_arrived() noexcept {
  if (!impl_->streaming.load() && impl_->hotplug_registered) {
    timeval no_wait{0, 0};
    libusb_handle_events_timeout_completed(impl_->context.get(), &no_wait, nullptr);
  }
  return impl_->arrivals.load();
}

}  // namespace respgate::usb
