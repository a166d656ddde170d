// See the header. Every libusb object taken here is released on every path: the device list,
// each configuration descriptor, each opened handle.
#include "drivers/usb/usb_context.hpp"

#include <libusb-1.0/libusb.h>

#include "drivers/usb/usb_configuration_bytes.hpp"

#include <filesystem>
#include <memory>
#include <utility>

namespace respgate::usb {

namespace {

constexpr std::uint8_t kVideoClass = 0x0e;

// "LIBUSB_ERROR_ACCESS (Access denied (insufficient permissions))"
std::string libusb_error_text(int code) {
  return std::string(libusb_error_name(code)) + " (" + libusb_strerror(code) + ")";
}

struct ConfigFree {
  void operator()(libusb_config_descriptor* c) const { libusb_free_config_descriptor(c); }
};
struct HandleClose {
  void operator()(libusb_device_handle* h) const { libusb_close(h); }
};
using ConfigPtr = std::unique_ptr<libusb_config_descriptor, ConfigFree>;
using HandlePtr = std::unique_ptr<libusb_device_handle, HandleClose>;

bool has_video_interface(const libusb_config_descriptor& c) {
  for (int i = 0; i < c.bNumInterfaces; ++i) {
    for (int a = 0; a < c.interface[i].num_altsetting; ++a) {
      if (c.interface[i].altsetting[a].bInterfaceClass == kVideoClass) return true;
    }
  }
  return false;
}

// Opening needs write access to the device node; without it the serial is left out, not the device.
void read_serial(libusb_device* device, std::uint8_t serial_index, UsbVideoDevice& out) {
  if (serial_index == 0) {
    out.serial_unavailable = "the device has no serial number string";
    return;
  }
  libusb_device_handle* raw = nullptr;
  const int opened = libusb_open(device, &raw);
  if (opened != LIBUSB_SUCCESS) {
    out.serial_unavailable = "cannot open the device: " + libusb_error_text(opened);
    return;
  }
  HandlePtr handle(raw);
  unsigned char text[256] = {};
  const int length = libusb_get_string_descriptor_ascii(handle.get(), serial_index, text, sizeof text);
  if (length < 0) {
    out.serial_unavailable = "cannot read the serial number: " + libusb_error_text(length);
    return;
  }
  out.serial.assign(reinterpret_cast<const char*>(text), static_cast<std::size_t>(length));
}

// The device as a video device, or false when it has no video interface (or no descriptors).
bool describe_device(libusb_device* device, UsbVideoDevice& out) {
  libusb_device_descriptor d{};
  if (libusb_get_device_descriptor(device, &d) != LIBUSB_SUCCESS) return false;
  libusb_config_descriptor* raw = nullptr;
  const int got = libusb_get_active_config_descriptor(device, &raw);
  ConfigPtr configuration(raw);
  const bool video_by_device_class = d.bDeviceClass == kVideoClass;
  if (got != LIBUSB_SUCCESS && !video_by_device_class) return false;
  if (got == LIBUSB_SUCCESS && !video_by_device_class && !has_video_interface(*configuration)) return false;

  out.vendor_id = d.idVendor;
  out.product_id = d.idProduct;
  out.bus_number = libusb_get_bus_number(device);
  out.device_address = libusb_get_device_address(device);
  if (got == LIBUSB_SUCCESS) {
    const std::vector<std::uint8_t> bytes = configuration_bytes(*configuration);
    out.descriptors = uvc::parse_uvc_descriptors(bytes);
  } else {
    out.configuration_error = "libusb_get_active_config_descriptor: " + libusb_error_text(got);
  }
  read_serial(device, d.iSerialNumber, out);
  return true;
}

UsbEnumeration no_usb_bus(std::string libusb_said) {
  UsbEnumeration e;
  e.outcome = UsbEnumerationOutcome::kNoUsbBus;
  e.message = "no USB bus on this machine: neither /sys/bus/usb nor /dev/bus/usb exists, and " + libusb_said;
  return e;
}

UsbEnumeration libusb_failed(std::string what) {
  UsbEnumeration e;
  e.outcome = UsbEnumerationOutcome::kLibusbFailed;
  e.message = std::move(what);
  return e;
}

}  // namespace

bool usb_bus_present() {
  std::error_code ignored;
  return std::filesystem::exists("/sys/bus/usb", ignored) || std::filesystem::exists("/dev/bus/usb", ignored);
}

UsbContext::UsbContext() {
  const int r = libusb_init(&context_);
  if (r != LIBUSB_SUCCESS) {
    context_ = nullptr;
    init_error_ = "libusb_init: " + libusb_error_text(r);
  }
}

UsbContext::~UsbContext() {
  if (context_ != nullptr) libusb_exit(context_);
}

UsbContext::UsbContext(UsbContext&& other) noexcept
    : context_(std::exchange(other.context_, nullptr)), init_error_(std::move(other.init_error_)) {}

UsbContext& UsbContext::operator=(UsbContext&& other) noexcept {
  if (this != &other) {
    if (context_ != nullptr) libusb_exit(context_);
    context_ = std::exchange(other.context_, nullptr);
    init_error_ = std::move(other.init_error_);
  }
  return *this;
}

UsbEnumeration UsbContext::list_video_devices() const {
  if (!ok()) return usb_bus_present() ? libusb_failed(init_error_) : no_usb_bus(init_error_ + " failed");
  libusb_device** list = nullptr;
  const ssize_t count = libusb_get_device_list(context_, &list);
  if (count < 0) {
    const std::string said = "libusb_get_device_list: " + libusb_error_text(static_cast<int>(count));
    return usb_bus_present() ? libusb_failed(said) : no_usb_bus(said + " failed");
  }
  UsbEnumeration e;
  e.usb_devices_seen = static_cast<std::size_t>(count);
  for (ssize_t i = 0; i < count; ++i) {
    UsbVideoDevice device;
    if (describe_device(list[i], device)) e.video_devices.push_back(std::move(device));
  }
  libusb_free_device_list(list, /*unref_devices=*/1);
  if (count == 0 && !usb_bus_present()) return no_usb_bus("libusb_get_device_list found 0 devices");
  return e;
}

UsbEnumeration list_video_devices() { return UsbContext().list_video_devices(); }

}  // namespace respgate::usb
