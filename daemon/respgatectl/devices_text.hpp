#pragma once
// One attached USB video device as `respgatectl devices` prints it: VID:PID, bus and address,
// serial (or why it is missing), then per interface the UVC version and device clock, the formats
// with their frame sizes and rates, and the endpoints of each alternate setting; a device whose
// descriptors were refused says so, with the offset and the reason.
#include <ostream>

#include "drivers/usb/usb_context.hpp"

namespace respgate::ctl {

void describe_video_device(std::ostream& out, const usb::UsbVideoDevice& device);

}  // namespace respgate::ctl
