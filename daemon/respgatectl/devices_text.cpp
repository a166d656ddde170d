// The text of `respgatectl devices` for one device: see devices_text.hpp.
#include "devices_text.hpp"
#include "text.hpp"

#include <ostream>
#include <string>

namespace respgate::ctl {

namespace {

const char* kind_name(uvc::UvcFormatKind kind) {
  return kind == uvc::UvcFormatKind::kUncompressed ? "uncompressed" : "frame-based";
}

std::string pixel_format_name(const uvc::UvcFormat& format) {
  if (format.pixel_code != uvc::UvcPixelCode::kUnknown) return to_string(format.pixel_code);
  return "unknown {" + uvc::format_uvc_guid(format.guid) + "}";
}

std::string rates_text(const uvc::UvcFrame& frame) {
  std::string text;
  const auto rates = frame.rates_hz();
  for (std::size_t i = 0; i < rates.size(); ++i) {
    if (i > 0) text += frame.continuous ? " to " : " ";
    text += strf("%.4g", rates[i]);
  }
  return text + " Hz";
}

void print_format(std::ostream& out, const uvc::UvcFormat& format) {
  out << strf("    format %u: %s (%s, %u bits per pixel)\n", format.format_index, pixel_format_name(format).c_str(),
              kind_name(format.kind), format.bits_per_pixel);
  for (const uvc::UvcFrame& frame : format.frames) {
    out << strf("      %ux%u  %s\n", frame.width_px, frame.height_px, rates_text(frame).c_str());
  }
}

void print_endpoints(std::ostream& out, const uvc::UvcStreamingInterface& s) {
  for (const uvc::UvcAlternateSetting& setting : s.alternate_settings) {
    for (const uvc::UvcEndpoint& e : setting.endpoints) {
      out << strf("    alternate setting %u: endpoint 0x%02x %s, %u bytes a packet", setting.alternate_setting,
                  e.address, to_string(e.transfer), e.max_packet_bytes);
      if (e.extra_transactions > 0) out << strf(" x%u transactions", 1u + e.extra_transactions);
      if (e.superspeed_max_burst > 0) out << strf(" x%u burst", 1u + e.superspeed_max_burst);
      out << strf(" (%u bytes a service interval)\n", e.bytes_per_service_interval());
    }
  }
}

}  // namespace

void describe_video_device(std::ostream& out, const usb::UsbVideoDevice& d) {
  out << strf("%04x:%04x  bus %03u address %03u  serial ", d.vendor_id, d.product_id, d.bus_number, d.device_address)
      << (d.serial.empty() ? "unavailable: " + d.serial_unavailable : d.serial) << '\n';
  if (!d.configuration_error.empty()) {
    out << "  " << d.configuration_error << '\n';
    return;
  }
  for (const uvc::UvcControlInterface& c : d.descriptors.control_interfaces) {
    out << strf("  video control interface %u: UVC %x.%02x, device clock %u Hz\n", c.interface_number,
                c.uvc_version_bcd >> 8, c.uvc_version_bcd & 0xff, c.clock_frequency_hz);
  }
  for (const uvc::UvcStreamingInterface& s : d.descriptors.streaming_interfaces) {
    out << strf("  video streaming interface %u:\n", s.interface_number);
    for (const uvc::UvcFormat& f : s.formats) print_format(out, f);
    print_endpoints(out, s);
  }
  if (!d.descriptors.ok()) {
    out << strf("  descriptors refused at byte %zu: %s (do not stream from this device)\n",
                d.descriptors.error_offset_bytes, to_string(d.descriptors.status));
  }
}

}  // namespace respgate::ctl
