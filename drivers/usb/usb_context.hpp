#pragma once
// The libusb edge: a libusb context owned by one object, and the list of attached USB video
// devices (interface class 0x0e) with what each offers, read from its configuration descriptor by
// drivers/usb/uvc_descriptors.hpp. No failure is thrown: each is an outcome with a message.
// libusb itself is not exposed: callers include this header only.
//
// A machine with no USB bus at all (a container, a virtual machine without a host controller)
// is not an error of libusb: on Linux, libusb_init() succeeds and the device list is empty. That
// case is told apart by looking for the kernel's USB interfaces (/sys/bus/usb and
// /dev/bus/usb), and reported as kNoUsbBus with what libusb said.
#include "drivers/usb/uvc_descriptors.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

struct libusb_context;

namespace respgate::usb {

struct UsbVideoDevice {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::uint8_t bus_number = 0;
  std::uint8_t device_address = 0;
  std::string serial;              // empty when the device has none or could not be opened
  std::string serial_unavailable;  // why the serial is missing ("" when it was read)
  uvc::UvcDeviceDescriptors descriptors;
  std::string configuration_error;  // libusb could not give the configuration descriptor
};

enum class UsbEnumerationOutcome : std::uint8_t {
  kListed,        // libusb listed the bus; video_devices may still be empty
  kNoUsbBus,      // this machine has no USB bus: nothing can be attached
  kLibusbFailed,  // libusb_init or libusb_get_device_list failed on a machine that has a bus
};

struct UsbEnumeration {
  UsbEnumerationOutcome outcome = UsbEnumerationOutcome::kListed;
  std::string message;               // for kNoUsbBus and kLibusbFailed: what happened, what libusb said
  std::size_t usb_devices_seen = 0;  // every USB device libusb listed, video or not
  std::vector<UsbVideoDevice> video_devices;
};

// Whether the kernel shows a USB subsystem here (/sys/bus/usb or /dev/bus/usb exists).
[[nodiscard]] bool usb_bus_present();

class UsbContext {
 public:
  UsbContext();  // calls libusb_init; a failure is kept, see ok() and init_error()
  ~UsbContext();
  UsbContext(const UsbContext&) = delete;
  UsbContext& operator=(const UsbContext&) = delete;
  UsbContext(UsbContext&& other) noexcept;
  UsbContext& operator=(UsbContext&& other) noexcept;

  [[nodiscard]] bool ok() const { return context_ != nullptr; }
  [[nodiscard]] const std::string& init_error() const { return init_error_; }
  [[nodiscard]] libusb_context* get() const { return context_; }

  [[nodiscard]] UsbEnumeration list_video_devices() const;

 private:
  libusb_context* context_ = nullptr;
  std::string init_error_;
};

// A context for the one call.
[[nodiscard]] UsbEnumeration list_video_devices();

}  // namespace respgate::usb
