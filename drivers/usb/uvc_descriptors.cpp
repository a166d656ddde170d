// Walks a configuration descriptor one descriptor at a time (bLength, bDescriptorType, ...) and
// keeps what a UVC frame source needs: the clock frequency, the formats with their frame sizes
// and intervals, and the streaming endpoints of every alternate setting. A descriptor's length is
// checked against the bytes left before it is looked at, and against its type's fixed fields
// before one of them is read; the device is not trusted to get either right.
#include "drivers/usb/uvc_descriptors.hpp"

#include <optional>

namespace respgate::uvc {

namespace {

using Bytes = std::span<const std::uint8_t>;

// USB 2.0 table 9-5, USB 3.2 table 9-6.
constexpr std::uint8_t kConfigurationType = 0x02;
constexpr std::uint8_t kInterfaceType = 0x04;
constexpr std::uint8_t kEndpointType = 0x05;
constexpr std::uint8_t kSuperSpeedCompanionType = 0x30;
// UVC 1.5 appendix A.
constexpr std::uint8_t kClassInterfaceType = 0x24;  // CS_INTERFACE
constexpr std::uint8_t kVideoClass = 0x0e;
constexpr std::uint8_t kVideoControlSubclass = 0x01;
constexpr std::uint8_t kVideoStreamingSubclass = 0x02;
constexpr std::uint8_t kControlHeader = 0x01;         // VC_HEADER
constexpr std::uint8_t kStreamingInputHeader = 0x01;  // VS_INPUT_HEADER
constexpr std::uint8_t kFormatUncompressed = 0x04;
constexpr std::uint8_t kFrameUncompressed = 0x05;
constexpr std::uint8_t kFormatFrameBased = 0x10;
constexpr std::uint8_t kFrameFrameBased = 0x11;

// The fixed part of each descriptor this parser reads, in bytes.
constexpr std::size_t kConfigurationBytes = 9;
constexpr std::size_t kInterfaceBytes = 9;
constexpr std::size_t kEndpointBytes = 7;
constexpr std::size_t kCompanionBytes = 6;
constexpr std::size_t kClassHeaderBytes = 3;     // bLength, bDescriptorType, bDescriptorSubtype
constexpr std::size_t kControlHeaderBytes = 12;  // up to bInCollection
constexpr std::size_t kInputHeaderBytes = 13;    // up to bControlSize
constexpr std::size_t kUncompressedFormatBytes = 27;
constexpr std::size_t kFrameBasedFormatBytes = 28;
constexpr std::size_t kFrameFixedBytes = 26;  // both frame layouts: the intervals begin at byte 26
constexpr std::size_t kContinuousIntervalBytes = 12;

std::uint16_t le16(Bytes d, std::size_t at) {
  return static_cast<std::uint16_t>(d[at] | (static_cast<unsigned>(d[at + 1]) << 8));
}
std::uint32_t le32(Bytes d, std::size_t at) {
  return static_cast<std::uint32_t>(d[at]) | (static_cast<std::uint32_t>(d[at + 1]) << 8) |
         (static_cast<std::uint32_t>(d[at + 2]) << 16) | (static_cast<std::uint32_t>(d[at + 3]) << 24);
}

enum class InterfaceKind : std::uint8_t { kOther, kControl, kStreaming };

// Where each frame layout keeps dwDefaultFrameInterval and bFrameIntervalType (UVC 1.5
// uncompressed payload table 3-2, frame-based payload table 3-2).
struct FrameLayout {
  std::size_t default_interval_at;
  std::size_t interval_type_at;
};
constexpr FrameLayout kUncompressedFrameLayout{21, 25};
constexpr FrameLayout kFrameBasedFrameLayout{17, 21};

class DescriptorWalker {
 public:
  explicit DescriptorWalker(UvcDeviceDescriptors& out) : out_(out) {}

  UvcDescriptorStatus take(Bytes d) {
    const bool follows_endpoint = last_was_streaming_endpoint_;
    last_was_streaming_endpoint_ = false;
    switch (d[1]) {
      case kInterfaceType: return on_interface(d);
      case kEndpointType: return on_endpoint(d);
      case kSuperSpeedCompanionType: return follows_endpoint ? on_companion(d) : UvcDescriptorStatus::kOk;
      case kClassInterfaceType: return on_class_interface(d);
      default: return UvcDescriptorStatus::kOk;  // audio, HID, strings of other functions: not ours
    }
  }

 private:
  UvcDescriptorStatus on_interface(Bytes d) {
    if (d.size() < kInterfaceBytes) return UvcDescriptorStatus::kDescriptorTooShort;
    const std::uint8_t number = d[2], alternate = d[3], cls = d[5], subclass = d[6];
    kind_ = InterfaceKind::kOther;
    format_ = std::nullopt;
    skipping_other_format_ = false;
    if (cls != kVideoClass) return UvcDescriptorStatus::kOk;
    if (subclass == kVideoControlSubclass) return open_control(number);
    if (subclass == kVideoStreamingSubclass) return open_streaming(number, alternate);
    return UvcDescriptorStatus::kOk;
  }

  [[nodiscard]] std::size_t video_interface_count() const {
    return out_.control_interfaces.size() + out_.streaming_interfaces.size();
  }

  UvcDescriptorStatus open_control(std::uint8_t number) {
    kind_ = InterfaceKind::kControl;
    for (std::size_t i = 0; i < out_.control_interfaces.size(); ++i) {
      if (out_.control_interfaces[i].interface_number == number) {
        control_ = i;
        return UvcDescriptorStatus::kOk;
      }
    }
    if (video_interface_count() >= kMaxUvcInterfaces) return UvcDescriptorStatus::kTooManyInterfaces;
    out_.control_interfaces.emplace_back().interface_number = number;
    control_ = out_.control_interfaces.size() - 1;
    return UvcDescriptorStatus::kOk;
  }

  UvcDescriptorStatus open_streaming(std::uint8_t number, std::uint8_t alternate) {
    kind_ = InterfaceKind::kStreaming;
    std::optional<std::size_t> found;
    for (std::size_t i = 0; i < out_.streaming_interfaces.size(); ++i) {
      if (out_.streaming_interfaces[i].interface_number == number) found = i;
    }
    if (!found) {
      if (video_interface_count() >= kMaxUvcInterfaces) return UvcDescriptorStatus::kTooManyInterfaces;
      out_.streaming_interfaces.emplace_back().interface_number = number;
      found = out_.streaming_interfaces.size() - 1;
    }
    streaming_ = *found;
    auto& settings = streaming().alternate_settings;
    if (settings.size() >= kMaxUvcAlternateSettings) return UvcDescriptorStatus::kTooManyInterfaces;
    settings.emplace_back().alternate_setting = alternate;
    return UvcDescriptorStatus::kOk;
  }

  UvcStreamingInterface& streaming() { return out_.streaming_interfaces[streaming_]; }

  UvcDescriptorStatus on_endpoint(Bytes d) {
    if (d.size() < kEndpointBytes) return UvcDescriptorStatus::kDescriptorTooShort;
    if (kind_ != InterfaceKind::kStreaming) return UvcDescriptorStatus::kOk;  // the control interrupt endpoint
    auto& endpoints = streaming().alternate_settings.back().endpoints;
    if (endpoints.size() >= kMaxUvcEndpointsPerSetting) return UvcDescriptorStatus::kTooManyInterfaces;
    const std::uint16_t max_packet = le16(d, 4);
    UvcEndpoint& e = endpoints.emplace_back();
    e.address = d[2];
    e.transfer = static_cast<UvcTransferType>(d[3] & 0x03);
    e.max_packet_bytes = static_cast<std::uint16_t>(max_packet & 0x07ff);
    e.extra_transactions = static_cast<std::uint8_t>((max_packet >> 11) & 0x03);
    last_was_streaming_endpoint_ = true;
    return UvcDescriptorStatus::kOk;
  }

  UvcDescriptorStatus on_companion(Bytes d) {
    if (d.size() < kCompanionBytes) return UvcDescriptorStatus::kDescriptorTooShort;
    UvcEndpoint& endpoint = streaming().alternate_settings.back().endpoints.back();
    endpoint.superspeed_max_burst = d[2];
    if (endpoint.transfer == UvcTransferType::kIsochronous) {
      endpoint.superspeed_iso_mult = static_cast<std::uint8_t>(d[3] & 0x03);
    }
    return UvcDescriptorStatus::kOk;
  }

  UvcDescriptorStatus on_class_interface(Bytes d) {
    if (kind_ == InterfaceKind::kOther) return UvcDescriptorStatus::kOk;
    if (d.size() < kClassHeaderBytes) return UvcDescriptorStatus::kDescriptorTooShort;
    return kind_ == InterfaceKind::kControl ? on_control_class(d) : on_streaming_class(d);
  }

  UvcDescriptorStatus on_control_class(Bytes d) {
    if (d[2] != kControlHeader) return UvcDescriptorStatus::kOk;  // terminals and units
    if (d.size() < kControlHeaderBytes) return UvcDescriptorStatus::kDescriptorTooShort;
    UvcControlInterface& control = out_.control_interfaces[control_];
    control.has_header = true;
    control.uvc_version_bcd = le16(d, 3);
    control.clock_frequency_hz = le32(d, 7);
    return UvcDescriptorStatus::kOk;
  }

  UvcDescriptorStatus on_streaming_class(Bytes d) {
    switch (d[2]) {
      case kStreamingInputHeader: return on_input_header(d);
      case kFormatUncompressed: return on_format(d, UvcFormatKind::kUncompressed, kUncompressedFormatBytes);
      case kFormatFrameBased: return on_format(d, UvcFormatKind::kFrameBased, kFrameBasedFormatBytes);
      case kFrameUncompressed: return on_frame(d, UvcFormatKind::kUncompressed, kUncompressedFrameLayout);
      case kFrameFrameBased: return on_frame(d, UvcFormatKind::kFrameBased, kFrameBasedFrameLayout);
      default: break;
    }
    // The other format subtypes (MJPEG, MPEG-2 TS, DV, stream-based, H.264, VP8 and the simulcast
    // forms) open formats this parser does not read: their frames are skipped with them.
    if (is_other_format(d[2])) {
      format_ = std::nullopt;
      skipping_other_format_ = true;
    }
    return UvcDescriptorStatus::kOk;  // still image frames, colour matching, frames of skipped formats
  }

  static bool is_other_format(std::uint8_t subtype) {
    switch (subtype) {
      case 0x06:
      case 0x0a:
      case 0x0c:
      case 0x12:
      case 0x13:
      case 0x15:
      case 0x16:
      case 0x18: return true;
      default: return false;
    }
  }

  UvcDescriptorStatus on_input_header(Bytes d) {
    if (d.size() < kInputHeaderBytes) return UvcDescriptorStatus::kDescriptorTooShort;
    UvcStreamingInterface& s = streaming();
    s.has_input_header = true;
    s.declared_format_count = d[3];
    s.header_endpoint_address = d[6];
    s.terminal_link = d[8];
    return UvcDescriptorStatus::kOk;
  }

  UvcDescriptorStatus on_format(Bytes d, UvcFormatKind kind, std::size_t fixed_bytes) {
    if (d.size() < fixed_bytes) return UvcDescriptorStatus::kDescriptorTooShort;
    auto& formats = streaming().formats;
    if (formats.size() >= kMaxUvcFormats) return UvcDescriptorStatus::kTooManyFormats;
    UvcFormat format;
    format.kind = kind;
    format.format_index = d[3];
    format.declared_frame_count = d[4];
    for (std::size_t i = 0; i < format.guid.size(); ++i) format.guid[i] = d[5 + i];
    format.pixel_code = identify_uvc_pixel_format(format.guid);
    format.bits_per_pixel = d[21];
    format.default_frame_index = d[22];
    formats.push_back(std::move(format));
    format_ = formats.size() - 1;
    skipping_other_format_ = false;
    return UvcDescriptorStatus::kOk;
  }

  UvcDescriptorStatus on_frame(Bytes d, UvcFormatKind kind, FrameLayout layout) {
    if (!format_) {
      return skipping_other_format_ ? UvcDescriptorStatus::kFrameDoesNotMatchFormat
                                    : UvcDescriptorStatus::kFrameBeforeFormat;
    }
    UvcFormat& format = streaming().formats[*format_];
    if (format.kind != kind) return UvcDescriptorStatus::kFrameDoesNotMatchFormat;
    if (format.frames.size() >= kMaxUvcFramesPerFormat) return UvcDescriptorStatus::kTooManyFrames;
    if (d.size() < kFrameFixedBytes) return UvcDescriptorStatus::kDescriptorTooShort;
    UvcFrame frame;
    frame.frame_index = d[3];
    frame.width_px = le16(d, 5);
    frame.height_px = le16(d, 7);
    frame.default_interval_100ns = le32(d, layout.default_interval_at);
    const UvcDescriptorStatus status = read_intervals(d, d[layout.interval_type_at], frame);
    if (status != UvcDescriptorStatus::kOk) return status;
    format.frames.push_back(std::move(frame));
    return UvcDescriptorStatus::kOk;
  }

  static UvcDescriptorStatus read_intervals(Bytes d, std::uint8_t interval_type, UvcFrame& frame) {
    if (interval_type == 0) {
      if (d.size() < kFrameFixedBytes + kContinuousIntervalBytes) return UvcDescriptorStatus::kDescriptorTooShort;
      frame.continuous = true;
      frame.min_interval_100ns = le32(d, kFrameFixedBytes);
      frame.max_interval_100ns = le32(d, kFrameFixedBytes + 4);
      frame.interval_step_100ns = le32(d, kFrameFixedBytes + 8);
      return frame.min_interval_100ns == 0 ? UvcDescriptorStatus::kZeroFrameInterval : UvcDescriptorStatus::kOk;
    }
    if (d.size() < kFrameFixedBytes + 4u * interval_type) return UvcDescriptorStatus::kDescriptorTooShort;
    frame.discrete_intervals_100ns.reserve(interval_type);
    for (std::size_t i = 0; i < interval_type; ++i) {
      const std::uint32_t interval = le32(d, kFrameFixedBytes + 4 * i);
      if (interval == 0) return UvcDescriptorStatus::kZeroFrameInterval;
      frame.discrete_intervals_100ns.push_back(interval);
    }
    return UvcDescriptorStatus::kOk;
  }

  UvcDeviceDescriptors& out_;
  InterfaceKind kind_ = InterfaceKind::kOther;
  std::size_t control_ = 0;
  std::size_t streaming_ = 0;
  std::optional<std::size_t> format_;  // the format the next frame descriptors belong to
  bool skipping_other_format_ = false;
  bool last_was_streaming_endpoint_ = false;
};

UvcDeviceDescriptors failed(UvcDeviceDescriptors out, UvcDescriptorStatus status, std::size_t offset) {
  out.status = status;
  out.error_offset_bytes = offset;
  return out;
}

// The configuration descriptor itself: its type, its length and how much wTotalLength covers.
UvcDescriptorStatus check_configuration_header(Bytes bytes) {
  if (bytes.size() < 2) return UvcDescriptorStatus::kTruncatedDescriptor;
  if (bytes[1] != kConfigurationType) return UvcDescriptorStatus::kNotAConfiguration;
  if (bytes[0] < 2) return UvcDescriptorStatus::kLengthTooSmall;
  if (bytes[0] > bytes.size()) return UvcDescriptorStatus::kLengthBeyondEnd;
  if (bytes[0] < kConfigurationBytes) return UvcDescriptorStatus::kDescriptorTooShort;
  const std::size_t total = le16(bytes, 2);
  if (total > bytes.size()) return UvcDescriptorStatus::kTotalLengthBeyondData;
  if (total < bytes[0]) return UvcDescriptorStatus::kDescriptorTooShort;
  return UvcDescriptorStatus::kOk;
}

}  // namespace

UvcDeviceDescriptors parse_uvc_descriptors(Bytes bytes) {
  UvcDeviceDescriptors out;
  if (bytes.empty()) return failed(std::move(out), UvcDescriptorStatus::kEmpty, 0);
  const UvcDescriptorStatus header = check_configuration_header(bytes);
  if (header != UvcDescriptorStatus::kOk) return failed(std::move(out), header, 0);

  const Bytes configuration = bytes.first(le16(bytes, 2));
  DescriptorWalker walker(out);
  for (std::size_t offset = configuration[0]; offset < configuration.size();) {
    const std::size_t remaining = configuration.size() - offset;
    if (remaining < 2) return failed(std::move(out), UvcDescriptorStatus::kTruncatedDescriptor, offset);
    const std::size_t length = configuration[offset];
    if (length < 2) return failed(std::move(out), UvcDescriptorStatus::kLengthTooSmall, offset);
    if (length > remaining) return failed(std::move(out), UvcDescriptorStatus::kLengthBeyondEnd, offset);
    const UvcDescriptorStatus status = walker.take(configuration.subspan(offset, length));
    if (status != UvcDescriptorStatus::kOk) return failed(std::move(out), status, offset);
    offset += length;
  }
  out.status = UvcDescriptorStatus::kOk;
  return out;
}

std::vector<double> UvcFrame::rates_hz() const {
  constexpr double kIntervalUnitsPerSecond = 1e7;  // intervals count 100 ns
  std::vector<double> rates;
  if (continuous) {
    rates.push_back(kIntervalUnitsPerSecond / min_interval_100ns);
    if (max_interval_100ns > min_interval_100ns) rates.push_back(kIntervalUnitsPerSecond / max_interval_100ns);
    return rates;
  }
  rates.reserve(discrete_intervals_100ns.size());
  for (std::uint32_t interval : discrete_intervals_100ns) rates.push_back(kIntervalUnitsPerSecond / interval);
  return rates;
}

std::uint32_t UvcEndpoint::bytes_per_service_interval() const {
  return static_cast<std::uint32_t>(max_packet_bytes) * (1u + extra_transactions) * (1u + superspeed_max_burst) *
         (1u + superspeed_iso_mult);
}

const char* to_string(UvcTransferType type) noexcept {
  switch (type) {
    case UvcTransferType::kControl: return "control";
    case UvcTransferType::kIsochronous: return "isochronous";
    case UvcTransferType::kBulk: return "bulk";
    case UvcTransferType::kInterrupt: return "interrupt";
  }
  return "?";
}

const char* to_string(UvcDescriptorStatus status) noexcept {
  switch (status) {
    case UvcDescriptorStatus::kOk: return "ok";
    case UvcDescriptorStatus::kEmpty: return "no configuration descriptor bytes";
    case UvcDescriptorStatus::kNotAConfiguration: return "the first descriptor is not a configuration descriptor";
    case UvcDescriptorStatus::kTruncatedDescriptor: return "a descriptor is cut off before its bLength and type";
    case UvcDescriptorStatus::kLengthTooSmall: return "a descriptor's bLength is 0 or 1";
    case UvcDescriptorStatus::kLengthBeyondEnd: return "a descriptor's bLength runs past the end of the configuration";
    case UvcDescriptorStatus::kTotalLengthBeyondData:
      return "the configuration's wTotalLength is more than the bytes received";
    case UvcDescriptorStatus::kDescriptorTooShort: return "a descriptor is shorter than the fields of its type";
    case UvcDescriptorStatus::kFrameBeforeFormat: return "a frame descriptor comes before any format descriptor";
    case UvcDescriptorStatus::kFrameDoesNotMatchFormat: return "a frame descriptor does not match its format's kind";
    case UvcDescriptorStatus::kZeroFrameInterval: return "a frame interval is 0";
    case UvcDescriptorStatus::kTooManyFormats: return "more formats than the parser accepts";
    case UvcDescriptorStatus::kTooManyFrames: return "more frames in one format than the parser accepts";
    case UvcDescriptorStatus::kTooManyInterfaces:
      return "more video interfaces, alternate settings or endpoints than the parser accepts";
  }
  return "?";
}

}  // namespace respgate::uvc
