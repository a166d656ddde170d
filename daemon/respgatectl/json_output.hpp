#pragma once
// The --json output of respgatectl status and devices (monitor's lines: monitor.cpp), one JSON
// object each. The field names are documented in docs/tools.md and stable: fields may be
// added, none is renamed or removed. Times are nanoseconds (_ns) or an ISO 8601 UTC text.
#include <nlohmann/json.hpp>

#include <cstdint>

#include "drivers/usb/usb_context.hpp"
#include "ipc/topics.hpp"

namespace respgate::ctl {

// ["not_armed", "out_of_window"]; [] for an empty mask; unknown bits as "bit<n>".
nlohmann::json hold_reasons_json(std::uint32_t mask);

nlohmann::json status_json(const respgate_v1_DaemonStatus& s);

// The enumeration of the USB bus, whatever its outcome.
nlohmann::json devices_json(const usb::UsbEnumeration& e);

}  // namespace respgate::ctl
