#pragma once
// libusb hands out a configuration descriptor already split into a tree (interfaces, alternate
// settings, endpoints) with the descriptors it does not know, such as every UVC class-specific
// one, kept as `extra` bytes at the node they followed. This writes the tree back into the
// device's byte order, so that drivers/usb/uvc_descriptors.hpp reads what the device sent
// without the device having to be opened (opening needs write access to /dev/bus/usb).
#include <libusb-1.0/libusb.h>

#include <cstdint>
#include <vector>

namespace respgate::usb {

// The configuration header (wTotalLength set to the bytes written), its extra bytes, then for
// each interface and alternate setting: the interface descriptor, its extra bytes, and each
// endpoint descriptor with its extra bytes (where libusb keeps the SuperSpeed companion).
[[nodiscard]] std::vector<std::uint8_t> configuration_bytes(const libusb_config_descriptor& configuration);

}  // namespace respgate::usb
