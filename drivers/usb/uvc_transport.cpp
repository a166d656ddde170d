#include "drivers/usb/uvc_transport.hpp"

namespace respgate::uvc {

const char* to_string(UvcTransportStatus status) noexcept {
  switch (status) {
    case UvcTransportStatus::kOk: return "ok";
    case UvcTransportStatus::kNoDevice: return "no such device";
    case UvcTransportStatus::kAccessDenied: return "access denied";
    case UvcTransportStatus::kBusy: return "device busy";
    case UvcTransportStatus::kNotSupported: return "stream not supported";
    case UvcTransportStatus::kNegotiationFailed: return "stream negotiation failed";
    case UvcTransportStatus::kIoError: return "USB I/O error";
  }
  return "unknown transport status";
}

}  // namespace respgate::uvc
