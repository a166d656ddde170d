// respgatectl's --json objects: see json_output.hpp, and docs/tools.md for every field.
#include "json_output.hpp"
#include "text.hpp"

#include "core/gating/hold_reasons.hpp"
#include "ipc/participant.hpp"

#include <sstream>
#include <string>

namespace respgate::ctl {

namespace {

using nlohmann::json;

std::string str(std::string_view v) { return std::string(v); }

const char* outcome_name(usb::UsbEnumerationOutcome outcome) {
  switch (outcome) {
    case usb::UsbEnumerationOutcome::kListed: return "listed";
    case usb::UsbEnumerationOutcome::kNoUsbBus: return "no_usb_bus";
    case usb::UsbEnumerationOutcome::kLibusbFailed: return "libusb_failed";
  }
  return "unknown";
}

json frame_json(const uvc::UvcFrame& frame) {
  return {{"width_px", frame.width_px},
          {"height_px", frame.height_px},
          {"rates_hz", frame.rates_hz()},
          {"continuous", frame.continuous}};
}

json format_json(const uvc::UvcFormat& format) {
  json frames = json::array();
  for (const uvc::UvcFrame& frame : format.frames) frames.push_back(frame_json(frame));
  return {{"format_index", format.format_index},
          {"pixel_format", format.pixel_code != uvc::UvcPixelCode::kUnknown ? to_string(format.pixel_code) : "unknown"},
          {"guid", uvc::format_uvc_guid(format.guid)},
          {"kind", format.kind == uvc::UvcFormatKind::kUncompressed ? "uncompressed" : "frame-based"},
          {"bits_per_pixel", format.bits_per_pixel},
          {"frames", frames}};
}

json endpoints_json(const uvc::UvcStreamingInterface& s) {
  json endpoints = json::array();
  for (const uvc::UvcAlternateSetting& setting : s.alternate_settings)
    for (const uvc::UvcEndpoint& e : setting.endpoints)
      endpoints.push_back({{"alternate_setting", setting.alternate_setting},
                           {"address", e.address},
                           {"transfer", to_string(e.transfer)},
                           {"max_packet_bytes", e.max_packet_bytes},
                           {"bytes_per_service_interval", e.bytes_per_service_interval()}});
  return endpoints;
}

json device_json(const usb::UsbVideoDevice& d) {
  json control = json::array(), streaming = json::array();
  for (const uvc::UvcControlInterface& c : d.descriptors.control_interfaces)
    control.push_back({{"interface_number", c.interface_number},
                       {"uvc_version", strf("%x.%02x", c.uvc_version_bcd >> 8, c.uvc_version_bcd & 0xff)},
                       {"clock_frequency_hz", c.clock_frequency_hz}});
  for (const uvc::UvcStreamingInterface& s : d.descriptors.streaming_interfaces) {
    json formats = json::array();
    for (const uvc::UvcFormat& f : s.formats) formats.push_back(format_json(f));
    streaming.push_back(
        {{"interface_number", s.interface_number}, {"formats", formats}, {"endpoints", endpoints_json(s)}});
  }
  json descriptors_error = nullptr;
  if (!d.descriptors.ok())
    descriptors_error = {{"offset_bytes", d.descriptors.error_offset_bytes},
                         {"status", to_string(d.descriptors.status)}};
  return {{"usb_id", strf("%04x:%04x", d.vendor_id, d.product_id)},
          {"vendor_id", d.vendor_id},
          {"product_id", d.product_id},
          {"bus_number", d.bus_number},
          {"device_address", d.device_address},
          {"serial", d.serial.empty() ? json(nullptr) : json(d.serial)},
          {"serial_unavailable", d.serial_unavailable},
          {"configuration_error", d.configuration_error},
          {"control_interfaces", control},
          {"streaming_interfaces", streaming},
          {"descriptors_error", descriptors_error}};
}

}  // namespace

json hold_reasons_json(std::uint32_t mask) {
  json names = json::array();
  if (mask == 0) return names;
  std::istringstream all(describe_hold_reasons(mask));
  for (std::string name; std::getline(all, name, '|');) names.push_back(name);
  return names;
}

json status_json(const respgate_v1_DaemonStatus& s) {
  using ipc::bounded_view;
  return {{"room_id", str(bounded_view(s.room_id))},
          {"state", str(bounded_view(s.state))},
          {"armed", s.armed},
          {"hold_reasons", hold_reasons_json(s.hold_reasons)},
          {"hold_reasons_mask", s.hold_reasons},
          {"source", str(bounded_view(s.source))},
          {"version", str(bounded_view(s.version))},
          {"wire_version", s.wire_version},
          {"status_utc", format_utc(s.status_utc_ns)},
          {"status_utc_ns", s.status_utc_ns},
          {"status_ns", s.status_ns},
          {"frame_rate_hz", s.frame_rate_hz},
          {"frames_received", s.frames_received},
          {"frames_dropped", s.frames_dropped},
          {"source_reopens", s.source_reopens},
          {"decisions_published", s.decisions_published},
          {"samples_dropped", s.samples_dropped},
          {"commands_rate_limited", s.commands_rate_limited},
          {"processing_p50_us", s.processing_p50_us},
          {"processing_max_us", s.processing_max_us},
          {"capture_to_publish_p99_us", s.capture_to_publish_p99_us},
          {"realtime_scheduling", s.realtime_scheduling},
          {"secured", s.secured},
          {"recording", str(bounded_view(s.recording))},
          {"recording_file", str(bounded_view(s.recording_file))},
          {"recording_bytes", s.recording_bytes},
          {"frames_not_recorded", s.frames_not_recorded},
          {"decisions_not_recorded", s.decisions_not_recorded},
          {"gate_mode", str(bounded_view(s.gate_mode))},
          {"breath_holds", s.breath_holds},
          {"last_hold_s", s.last_hold_s},
          {"breath_hold_total_s", s.breath_hold_total_s}};
}

json devices_json(const usb::UsbEnumeration& e) {
  json devices = json::array();
  for (const usb::UsbVideoDevice& d : e.video_devices) devices.push_back(device_json(d));
  return {{"outcome", outcome_name(e.outcome)},
          {"message", e.message},
          {"usb_devices_seen", e.usb_devices_seen},
          {"video_devices", devices}};
}

}  // namespace respgate::ctl
