#pragma once
// The USB transport of a UVC camera behind an interface, so that the layers above it (frame
// assembly, the frame source) run the same on a real device over libusb and on payload
// streams fed by tests. The transport opens the device, negotiates the stream (probe and
// commit), and then delivers every payload it receives to its listener, on a thread of its own,
// until stop(). It allocates at open() only; the listener's calls must not block.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "drivers/usb/uvc_descriptors.hpp"
#include "drivers/usb/uvc_frame_format.hpp"

namespace respgate::uvc {

// Called on the transport's event thread, in the order the payloads arrived.
class UvcStreamListener {
 public:
  virtual ~UvcStreamListener() = default;
  // One payload as received (header and data), with the host's CLOCK_MONOTONIC receive time.
  virtual void on_payload(std::span<const std::uint8_t> payload, std::int64_t host_receive_ns) noexcept = 0;
  // Payloads were lost: a stall, a timeout, an isochronous packet error, an overflow.
  virtual void on_transport_gap() noexcept = 0;
  // The device went away; nothing more arrives until the transport is opened again.
  virtual void on_disconnect() noexcept = 0;
};

// Which camera and which stream.
struct UvcStreamRequest {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial;  // empty: the first device with this VID:PID
  UvcFrameFormat format;
  // The format's GUID, for the layouts UVC has none for (amplitude beside the depth, raw
  // correlation planes: the camera vendor's); none for Z16.
  std::optional<UvcGuid> format_guid;
  std::uint32_t frame_interval_100ns = 500000;  // 20 Hz
};

// What the device agreed to at commit.
struct UvcNegotiatedStream {
  UvcFrameFormat format;
  std::uint32_t frame_interval_100ns = 0;
  std::uint32_t max_payload_bytes = 0;   // dwMaxPayloadTransferSize
  std::uint32_t max_frame_bytes = 0;     // dwMaxVideoFrameSize
  std::uint32_t clock_frequency_hz = 0;  // the device clock of PTS and SCR (dwClockFrequency)
  bool isochronous = true;               // false: bulk
};

enum class UvcTransportStatus : std::uint8_t {
  kOk,
  kNoDevice,           // no device with this VID:PID (and serial) is attached, or no USB bus
  kAccessDenied,       // attached, but this user may not open it (udev rule missing)
  kBusy,               // another process or driver holds its interface
  kNotSupported,       // it offers no stream of this format, size or rate
  kNegotiationFailed,  // probe or commit failed or was answered with something unusable
  kIoError,            // any other USB failure
};

struct UvcTransportResult {
  UvcTransportStatus status = UvcTransportStatus::kOk;
  std::string message;  // what failed, in words an engineer on call can act on
  [[nodiscard]] bool ok() const { return status == UvcTransportStatus::kOk; }
};

class UvcTransport {
 public:
  virtual ~UvcTransport() = default;
  // Finds and opens the device, negotiates the stream and allocates the transfers.
  virtual UvcTransportResult open(const UvcStreamRequest& request, UvcNegotiatedStream& negotiated) = 0;
  // Starts streaming; the listener is called on the transport's thread until stop().
  virtual UvcTransportResult start(UvcStreamListener& listener) = 0;
  // Stops streaming and joins the transport's thread; no listener call after it returns.
  virtual void stop() noexcept = 0;
  // Releases the device (after stop()); open() may be called again, e.g. after a reconnect.
  virtual void close() noexcept = 0;
};

[[nodiscard]] const char* to_string(UvcTransportStatus status) noexcept;

}  // namespace respgate::uvc
