// See the header. The byte offsets are those of UVC 1.5 table 4-75 ("Video Probe and Commit
// Controls"); every multi-byte field is little endian.
#include "drivers/usb/uvc_probe_commit.hpp"

#include <algorithm>
#include <limits>
#include <vector>

namespace respgate::uvc {

namespace {

void put16(std::span<std::uint8_t> out, std::size_t at, std::uint16_t v) {
  out[at] = static_cast<std::uint8_t>(v & 0xff);
  out[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

void put32(std::span<std::uint8_t> out, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

void put64(std::span<std::uint8_t> out, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint16_t get16(std::span<const std::uint8_t> in, std::size_t at) {
  return static_cast<std::uint16_t>(in[at] | (in[at + 1] << 8));
}

std::uint32_t get32(std::span<const std::uint8_t> in, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(in[at + i]) << (8 * i);
  return v;
}

std::uint64_t get64(std::span<const std::uint8_t> in, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(in[at + i]) << (8 * i);
  return v;
}

std::string size_text(std::uint32_t width_px, std::uint32_t height_px) {
  return std::to_string(width_px) + "x" + std::to_string(height_px);
}

std::string version_text(std::uint16_t bcd) {
  const char digits[] = "0123456789abcdef";
  std::string minor{digits[(bcd >> 4) & 0xf], digits[bcd & 0xf]};
  return std::to_string((bcd >> 8) & 0xff) + "." + minor;
}

bool format_carries(const UvcFormat& f, UvcPixelLayout layout, const UvcGuid* guid) {
  // A vendor's layout (amplitude beside the depth, raw correlation planes) has its own GUID and
  // the layout's bits per pixel.
  const auto layout_bits = static_cast<std::uint8_t>(8 * UvcFrameFormat{0, 0, layout}.bytes_per_pixel());
  if (guid != nullptr) return f.guid == *guid && (f.bits_per_pixel == 0 || f.bits_per_pixel == layout_bits);
  if (layout != UvcPixelLayout::kDepthZ16) return false;
  return f.pixel_code == UvcPixelCode::kZ16 && (f.bits_per_pixel == 0 || f.bits_per_pixel == 16);
}

std::string intervals_text(const UvcFrame& frame) {
  if (frame.continuous) {
    return std::to_string(frame.min_interval_100ns) + " to " + std::to_string(frame.max_interval_100ns) +
           " in steps of " + std::to_string(frame.interval_step_100ns);
  }
  std::string text;
  for (std::uint32_t i : frame.discrete_intervals_100ns) text += (text.empty() ? "" : ", ") + std::to_string(i);
  return text.empty() ? "none" : text;
}

std::string probe_text(const UvcProbeCommitBlock& b) {
  return "format " + std::to_string(b.format_index) + ", frame " + std::to_string(b.frame_index) + ", interval " +
         std::to_string(b.frame_interval_100ns) + " x 100 ns";
}

UvcNegotiation failed(UvcTransportStatus status, std::string message) {
  UvcNegotiation n;
  n.status = status;
  n.message = std::move(message);
  return n;
}

// A negative return of the channel: the device went away, refused (stalled) or did not answer.
UvcNegotiation channel_failed(const std::string& step, int code) {
  std::string text = step + " failed: " + uvc_channel_error_name(code);
  if (code == kUvcChannelErrorPipe) {
    return failed(UvcTransportStatus::kNegotiationFailed, text + " (the device stalled the request: it refused it)");
  }
  if (code == kUvcChannelErrorNoDevice) return failed(UvcTransportStatus::kNoDevice, text + " (the device went away)");
  return failed(UvcTransportStatus::kIoError, text);
}

}  // namespace

std::size_t uvc_probe_commit_length_bytes(std::uint16_t uvc_version_bcd) noexcept {
  if (uvc_version_bcd >= 0x0150) return kUvcProbeLength15Bytes;
  if (uvc_version_bcd >= 0x0110) return kUvcProbeLength11Bytes;
  return kUvcProbeLength10Bytes;
}

bool encode_uvc_probe_commit(const UvcProbeCommitBlock& b, std::span<std::uint8_t> out) noexcept {
  const std::size_t n = out.size();
  if (n != kUvcProbeLength10Bytes && n != kUvcProbeLength11Bytes && n != kUvcProbeLength15Bytes) return false;
  put16(out, 0, b.hint_bits);
  out[2] = b.format_index;
  out[3] = b.frame_index;
  put32(out, 4, b.frame_interval_100ns);
  put16(out, 8, b.key_frame_rate);
  put16(out, 10, b.p_frame_rate);
  put16(out, 12, b.compression_quality);
  put16(out, 14, b.compression_window_size);
  put16(out, 16, b.delay_ms);
  put32(out, 18, b.max_video_frame_bytes);
  put32(out, 22, b.max_payload_transfer_bytes);
  if (n >= kUvcProbeLength11Bytes) {
    put32(out, 26, b.clock_frequency_hz);
    out[30] = b.framing_info_bits;
    out[31] = b.preferred_version;
    out[32] = b.min_version;
    out[33] = b.max_version;
  }
  if (n >= kUvcProbeLength15Bytes) {
    out[34] = b.usage;
    out[35] = b.bit_depth_luma;
    out[36] = b.settings_bits;
    out[37] = b.max_reference_frames_plus1;
    put16(out, 38, b.rate_control_modes_bits);
    put64(out, 40, b.layout_per_stream_bits);
  }
  return true;
}

bool decode_uvc_probe_commit(std::span<const std::uint8_t> in, UvcProbeCommitBlock& b) noexcept {
  if (in.size() < kUvcProbeLength10Bytes) return false;
  b = UvcProbeCommitBlock{};
  b.hint_bits = get16(in, 0);
  b.format_index = in[2];
  b.frame_index = in[3];
  b.frame_interval_100ns = get32(in, 4);
  b.key_frame_rate = get16(in, 8);
  b.p_frame_rate = get16(in, 10);
  b.compression_quality = get16(in, 12);
  b.compression_window_size = get16(in, 14);
  b.delay_ms = get16(in, 16);
  b.max_video_frame_bytes = get32(in, 18);
  b.max_payload_transfer_bytes = get32(in, 22);
  if (in.size() >= kUvcProbeLength11Bytes) {
    b.clock_frequency_hz = get32(in, 26);
    b.framing_info_bits = in[30];
    b.preferred_version = in[31];
    b.min_version = in[32];
    b.max_version = in[33];
  }
  if (in.size() >= kUvcProbeLength15Bytes) {
    b.usage = in[34];
    b.bit_depth_luma = in[35];
    b.settings_bits = in[36];
    b.max_reference_frames_plus1 = in[37];
    b.rate_control_modes_bits = get16(in, 38);
    b.layout_per_stream_bits = get64(in, 40);
  }
  return true;
}

std::uint32_t nearest_uvc_frame_interval(const UvcFrame& frame, std::uint32_t interval_100ns) noexcept {
  if (frame.continuous) {
    const std::uint32_t lo = frame.min_interval_100ns;
    const std::uint32_t hi = std::max(frame.max_interval_100ns, lo);
    const std::uint32_t clamped = std::clamp(interval_100ns, lo, hi);
    const std::uint32_t step = frame.interval_step_100ns;
    if (step == 0) return clamped;
    // 64-bit: lo + k x step may pass 2^32 before it is clamped back below hi.
    const std::uint64_t k = (static_cast<std::uint64_t>(clamped - lo) + step / 2) / step;
    std::uint64_t snapped = lo + k * step;
    while (snapped > hi) snapped -= step;
    return static_cast<std::uint32_t>(snapped);
  }
  std::uint32_t best = 0;
  std::uint64_t best_distance = std::numeric_limits<std::uint64_t>::max();
  for (std::uint32_t candidate : frame.discrete_intervals_100ns) {
    const std::uint64_t distance = candidate > interval_100ns ? candidate - interval_100ns : interval_100ns - candidate;
    if (distance < best_distance || (distance == best_distance && candidate < best)) {
      best = candidate;
      best_distance = distance;
    }
  }
  return best;
}

bool uvc_frame_offers_interval(const UvcFrame& frame, std::uint32_t interval_100ns) noexcept {
  if (frame.continuous) {
    if (interval_100ns < frame.min_interval_100ns || interval_100ns > frame.max_interval_100ns) return false;
    return frame.interval_step_100ns == 0 ||
           (interval_100ns - frame.min_interval_100ns) % frame.interval_step_100ns == 0;
  }
  return std::find(frame.discrete_intervals_100ns.begin(), frame.discrete_intervals_100ns.end(), interval_100ns) !=
         frame.discrete_intervals_100ns.end();
}

UvcStreamSelection select_uvc_stream(const UvcStreamingInterface& interface, const UvcFrameFormat& format,
                                     std::uint32_t interval_100ns, const UvcGuid* format_guid) {
  UvcStreamSelection s;
  const std::string wanted = size_text(format.width_px, format.height_px) + " " + to_string(format.layout);
  if (format_guid == nullptr && format.layout != UvcPixelLayout::kDepthZ16) {
    s.status = UvcTransportStatus::kNotSupported;
    s.message = "no format GUID is known for " + std::string(to_string(format.layout)) +
                ": the camera's own GUID for it must be given";
    return s;
  }
  std::string sizes_offered;
  bool any_format = false;
  for (const UvcFormat& f : interface.formats) {
    if (!format_carries(f, format.layout, format_guid)) continue;
    any_format = true;
    for (const UvcFrame& frame : f.frames) {
      if (frame.width_px == format.width_px && frame.height_px == format.height_px) {
        s.format_index = f.format_index;
        s.frame_index = frame.frame_index;
        s.frame_interval_100ns = nearest_uvc_frame_interval(frame, interval_100ns);
        s.frame = frame;
        if (s.frame_interval_100ns == 0) {
          s.status = UvcTransportStatus::kNotSupported;
          s.message = "format " + std::to_string(f.format_index) + " frame " + std::to_string(frame.frame_index) +
                      " (" + size_text(frame.width_px, frame.height_px) + ") offers no frame interval";
        }
        return s;
      }
      sizes_offered += (sizes_offered.empty() ? "" : ", ") + size_text(frame.width_px, frame.height_px);
    }
  }
  s.status = UvcTransportStatus::kNotSupported;
  if (any_format) {
    s.message = "interface " + std::to_string(interface.interface_number) + " offers no " + wanted +
                " frame; its sizes are " + (sizes_offered.empty() ? std::string("none") : sizes_offered);
    return s;
  }
  std::string formats;
  for (const UvcFormat& f : interface.formats) {
    formats += (formats.empty() ? "" : ", ") + std::string(to_string(f.pixel_code)) + " " + format_uvc_guid(f.guid) +
               " " + std::to_string(f.bits_per_pixel) + " bits";
  }
  s.message = "interface " + std::to_string(interface.interface_number) + " has no format for " + wanted +
              "; its formats are " + (formats.empty() ? std::string("none") : formats);
  return s;
}

std::string uvc_channel_error_name(int code) {
  switch (code) {
    case 0: return "LIBUSB_SUCCESS";
    case -1: return "LIBUSB_ERROR_IO";
    case -2: return "LIBUSB_ERROR_INVALID_PARAM";
    case -3: return "LIBUSB_ERROR_ACCESS";
    case -4: return "LIBUSB_ERROR_NO_DEVICE";
    case -5: return "LIBUSB_ERROR_NOT_FOUND";
    case -6: return "LIBUSB_ERROR_BUSY";
    case -7: return "LIBUSB_ERROR_TIMEOUT";
    case -8: return "LIBUSB_ERROR_OVERFLOW";
    case -9: return "LIBUSB_ERROR_PIPE";
    case -10: return "LIBUSB_ERROR_INTERRUPTED";
    case -11: return "LIBUSB_ERROR_NO_MEM";
    case -12: return "LIBUSB_ERROR_NOT_SUPPORTED";
    case -99: return "LIBUSB_ERROR_OTHER";
    default: return "LIBUSB_ERROR_" + std::to_string(code);
  }
}

UvcNegotiation negotiate_uvc_stream(UvcControlChannel& channel, std::uint8_t streaming_interface,
                                    std::uint16_t uvc_version_bcd, const UvcStreamSelection& selection,
                                    std::size_t frame_bytes) {
  const std::size_t length = uvc_probe_commit_length_bytes(uvc_version_bcd);
  const std::string block_text = std::to_string(length) + "-byte block of UVC " + version_text(uvc_version_bcd);
  const std::string on_interface = " on interface " + std::to_string(streaming_interface);
  std::vector<std::uint8_t> bytes(length, 0);

  UvcProbeCommitBlock asked;
  asked.hint_bits = kUvcHintFrameIntervalFixed;
  asked.format_index = selection.format_index;
  asked.frame_index = selection.frame_index;
  asked.frame_interval_100ns = selection.frame_interval_100ns;
  (void)encode_uvc_probe_commit(asked, bytes);  // length is one of the three by construction

  const std::string set_probe =
      "SET_CUR VS_PROBE_CONTROL (" + probe_text(asked) + ", " + block_text + ")" + on_interface;
  int r = channel.control_transfer(kUvcRequestTypeSetInterface, kUvcSetCur, kUvcVsProbeControl << 8,
                                   streaming_interface, bytes, kUvcStreamingControlTimeoutMs);
  if (r < 0) return channel_failed(set_probe, r);
  if (static_cast<std::size_t>(r) != length) {
    return failed(UvcTransportStatus::kNegotiationFailed,
                  set_probe + " took " + std::to_string(r) + " of " + std::to_string(length) + " bytes");
  }

  std::fill(bytes.begin(), bytes.end(), std::uint8_t{0});
  const std::string get_probe = "GET_CUR VS_PROBE_CONTROL (" + block_text + ")" + on_interface;
  r = channel.control_transfer(kUvcRequestTypeGetInterface, kUvcGetCur, kUvcVsProbeControl << 8, streaming_interface,
                               bytes, kUvcStreamingControlTimeoutMs);
  if (r < 0) return channel_failed(get_probe, r);
  // The kernel's uvcvideo refuses a short answer as well: the fields past it would be guesses.
  if (static_cast<std::size_t>(r) != length) {
    return failed(UvcTransportStatus::kNegotiationFailed,
                  get_probe + " answered " + std::to_string(r) + " of " + std::to_string(length) + " bytes");
  }
  UvcProbeCommitBlock answer;
  (void)decode_uvc_probe_commit(bytes, answer);

  const std::string answered = "the device answered the probe of " + probe_text(asked) + " with " + probe_text(answer);
  if (answer.format_index != asked.format_index || answer.frame_index != asked.frame_index) {
    return failed(UvcTransportStatus::kNegotiationFailed, answered + ": another format or frame than asked");
  }
  const std::string frame_text = "frame " + std::to_string(selection.frame_index) + " (" +
                                 size_text(selection.frame.width_px, selection.frame.height_px) + ")";
  if (!uvc_frame_offers_interval(selection.frame, answer.frame_interval_100ns)) {
    return failed(UvcTransportStatus::kNegotiationFailed, answered + ": an interval " + frame_text +
                                                              " does not offer (it offers " +
                                                              intervals_text(selection.frame) + ")");
  }
  if (answer.max_video_frame_bytes < frame_bytes) {
    return failed(UvcTransportStatus::kNegotiationFailed,
                  answered + " and dwMaxVideoFrameSize " + std::to_string(answer.max_video_frame_bytes) +
                      " bytes, less than the " + std::to_string(frame_bytes) + " bytes of a " + frame_text);
  }
  if (answer.max_payload_transfer_bytes == 0) {
    return failed(UvcTransportStatus::kNegotiationFailed, answered + " and dwMaxPayloadTransferSize 0 bytes");
  }

  // Commit what the device answered, not what was asked: the answer is the state it agreed to.
  std::fill(bytes.begin(), bytes.end(), std::uint8_t{0});
  (void)encode_uvc_probe_commit(answer, bytes);
  const std::string set_commit = "SET_CUR VS_COMMIT_CONTROL (" + probe_text(answer) + ", " + block_text + ")" +
                                 on_interface + ", after the device accepted the probe";
  r = channel.control_transfer(kUvcRequestTypeSetInterface, kUvcSetCur, kUvcVsCommitControl << 8, streaming_interface,
                               bytes, kUvcStreamingControlTimeoutMs);
  if (r < 0) return channel_failed(set_commit, r);
  if (static_cast<std::size_t>(r) != length) {
    return failed(UvcTransportStatus::kNegotiationFailed,
                  set_commit + " took " + std::to_string(r) + " of " + std::to_string(length) + " bytes");
  }

  UvcNegotiation n;
  n.committed = answer;
  n.interval_changed_by_device = answer.frame_interval_100ns != asked.frame_interval_100ns;
  if (n.interval_changed_by_device) {
    n.message = "the device moved the frame interval from " + std::to_string(asked.frame_interval_100ns) + " to " +
                std::to_string(answer.frame_interval_100ns) + " x 100 ns (" + frame_text + " offers " +
                intervals_text(selection.frame) + ")";
  }
  return n;
}

UvcEndpointChoice choose_uvc_alternate_setting(const UvcStreamingInterface& interface,
                                               std::uint32_t max_payload_transfer_bytes) {
  UvcEndpointChoice c;
  const std::string on_interface = "interface " + std::to_string(interface.interface_number);
  // The input header names the endpoint the video comes on; without one, any IN endpoint.
  auto is_video_in = [&](const UvcEndpoint& e) {
    return (e.address & 0x80) != 0 &&
           (interface.header_endpoint_address == 0 || e.address == interface.header_endpoint_address);
  };
  for (const UvcAlternateSetting& a : interface.alternate_settings) {
    if (a.alternate_setting != 0) continue;
    for (const UvcEndpoint& e : a.endpoints) {
      if (e.transfer == UvcTransferType::kBulk && is_video_in(e)) {
        c.isochronous = false;
        c.alternate_setting = 0;
        c.endpoint = e;
        return c;
      }
    }
  }
  const UvcEndpoint* best = nullptr;
  std::uint8_t best_setting = 0;
  std::uint32_t largest_bytes = 0;
  for (const UvcAlternateSetting& a : interface.alternate_settings) {
    for (const UvcEndpoint& e : a.endpoints) {
      if (e.transfer != UvcTransferType::kIsochronous || !is_video_in(e)) continue;
      const std::uint32_t bytes = e.bytes_per_service_interval();
      largest_bytes = std::max(largest_bytes, bytes);
      if (bytes < max_payload_transfer_bytes) continue;
      if (best == nullptr || bytes < best->bytes_per_service_interval()) {
        best = &e;
        best_setting = a.alternate_setting;
      }
    }
  }
  if (best == nullptr) {
    c.status = UvcTransportStatus::kNotSupported;
    c.message = largest_bytes == 0
                    ? on_interface + " has no bulk IN endpoint in alternate setting 0 and no isochronous IN endpoint"
                    : on_interface + ": no isochronous alternate setting moves the " +
                          std::to_string(max_payload_transfer_bytes) +
                          " bytes per microframe the device asked for (dwMaxPayloadTransferSize); the largest moves " +
                          std::to_string(largest_bytes);
    return c;
  }
  c.isochronous = true;
  c.alternate_setting = best_setting;
  c.endpoint = *best;
  c.bytes_per_service_interval = best->bytes_per_service_interval();
  return c;
}

}  // namespace respgate::uvc
