#include "drivers/usb/uvc_frame_source.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "drivers/clock.hpp"

namespace respgate::uvc {

namespace {

static_assert(std::is_trivially_copyable_v<UvcAssemblyCounters>);
static_assert(sizeof(UvcAssemblyCounters) % sizeof(std::uint64_t) == 0, "the assembly counters are all u64");

std::string camera_name(const UvcStreamRequest& request) {
  char text[64];
  std::snprintf(text, sizeof text, "UVC camera %04x:%04x", request.vendor_id, request.product_id);
  std::string name = text;
  name += request.serial.empty() ? " (the first attached)" : " serial \"" + request.serial + "\"";
  return name;
}

std::string size_text(std::uint32_t width, std::uint32_t height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

std::string rate_text(std::uint32_t frame_interval_100ns) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f Hz", frame_interval_100ns > 0 ? 1e7 / frame_interval_100ns : 0.0);
  return text;
}

// The caller's preconditions (std::invalid_argument), checked before anything is opened.
const UvcFrameSourceConfig& validated(const UvcFrameSourceConfig& config) {
  const UvcFrameFormat& format = config.request.format;
  const std::string who = "UvcFrameSource for " + camera_name(config.request) + ": ";
  if (format.width_px == 0 || format.height_px == 0)
    throw std::invalid_argument(who + "the requested format has no pixels (" +
                                size_text(format.width_px, format.height_px) + ")");
  if (format.bytes_per_pixel() == 0) throw std::invalid_argument(who + "the requested pixel layout is unknown");
  if (config.intrinsics.width < 0 || config.intrinsics.height < 0 ||
      static_cast<std::uint32_t>(config.intrinsics.width) != format.width_px ||
      static_cast<std::uint32_t>(config.intrinsics.height) != format.height_px)
    throw std::invalid_argument(who + "the intrinsics are for " + std::to_string(config.intrinsics.width) + "x" +
                                std::to_string(config.intrinsics.height) + " pixels, the requested stream is " +
                                size_text(format.width_px, format.height_px));
  if (!(config.depth_unit_mm > 0.0f) || !std::isfinite(config.depth_unit_mm))
    throw std::invalid_argument(who + "the depth unit must be a positive number of mm");
  if (config.request.frame_interval_100ns == 0) throw std::invalid_argument(who + "the requested frame interval is 0");
  if (format.layout == UvcPixelLayout::kRawCorrelationPlanes16) {
    if (!(config.raw.modulation_hz > 0.0) || !std::isfinite(config.raw.modulation_hz))
      throw std::invalid_argument(who + "raw correlation samples need a positive modulation frequency");
    if (!(config.raw.min_amplitude >= 0.0) || !std::isfinite(config.raw.min_amplitude))
      throw std::invalid_argument(who + "the raw decode's minimum amplitude must be finite and >= 0");
  }
  return config;
}

UvcTransport& dereferenced(const std::unique_ptr<UvcTransport>& transport) {
  if (!transport) throw std::invalid_argument("UvcFrameSource: no transport");
  return *transport;
}

std::string transport_failure(const char* what, const UvcTransportResult& result) {
  std::string text = std::string(what) + ": " + to_string(result.status);
  if (!result.message.empty()) text += ": " + result.message;
  return text;
}

// A longer timeout is the caller's mistake (its loop would not beat); capped so the deadline
// cannot overflow.
constexpr std::int64_t kMaxTimeout_ns = 3600'000'000'000;

std::uint16_t le16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }

void unpack_plane(const std::uint8_t* bytes, std::uint16_t* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) out[i] = le16(bytes + 2 * i);
}

}  // namespace

UvcFrameSource::UvcFrameSource(UvcTransport& transport, const UvcFrameSourceConfig& config)
    : UvcFrameSource(transport, nullptr, config) {}

UvcFrameSource::UvcFrameSource(std::unique_ptr<UvcTransport> transport, const UvcFrameSourceConfig& config)
    : UvcFrameSource(dereferenced(transport), std::move(transport), config) {}

UvcFrameSource::UvcFrameSource(UvcTransport& transport, std::unique_ptr<UvcTransport>&& owned,
                               const UvcFrameSourceConfig& config)
    : owned_transport_(std::move(owned)),
      transport_(transport),
      config_(validated(config)),
      pixels_(static_cast<std::size_t>(config.request.format.width_px) * config.request.format.height_px),
      assembler_(config.request.format, sink_, config.header_policy),
      slots_(std::make_unique<Slot[]>(kRingSlots)) {
  decode_params_.saturation_level = config_.raw.saturation_level;
  decode_params_.min_amplitude = config_.raw.min_amplitude;
  decode_params_.depth_unit_mm = config_.depth_unit_mm;
  const int width = config_.intrinsics.width;
  const int height = config_.intrinsics.height;
  for (Index i = 0; i < kRingSlots; ++i) {
    Slot& slot = slots_[i];
    if (raw_layout()) {
      slot.raw.resize(width, height);
      slot.raw.modulation_hz = config_.raw.modulation_hz;
    } else {
      slot.frame.resize(width, height);
      // Written once: a Z16 stream never overwrites it.
      std::fill(slot.frame.amplitude.begin(), slot.frame.amplitude.end(), config_.amplitude_without_y16);
    }
    free_.try_push(i);
  }

  UvcNegotiatedStream negotiated;
  const UvcTransportResult opened = transport_.open(config_.request, negotiated);
  if (!opened.ok()) throw std::runtime_error(camera_name(config_.request) + ": " + transport_failure("open", opened));
  const std::string problem = check_negotiated(negotiated, true);
  if (!problem.empty()) {
    transport_.close();
    throw std::runtime_error(camera_name(config_.request) + ": " + problem);
  }
  negotiated_ = negotiated;
  reset_device_clock(negotiated.clock_frequency_hz);
  const UvcTransportResult started = transport_.start(*this);
  if (!started.ok()) {
    transport_.close();
    throw std::runtime_error(camera_name(config_.request) + ": " + transport_failure("start streaming", started));
  }
}

UvcFrameSource::~UvcFrameSource() {
  transport_.stop();
  transport_.close();
}

bool UvcFrameSource::raw_layout() const {
  return config_.request.format.layout == UvcPixelLayout::kRawCorrelationPlanes16;
}

std::string UvcFrameSource::check_negotiated(const UvcNegotiatedStream& n, bool first_open) const {
  const UvcFrameFormat& want = config_.request.format;
  if (n.format.width_px != want.width_px || n.format.height_px != want.height_px)
    return "the camera agreed to " + size_text(n.format.width_px, n.format.height_px) +
           " pixels, but the intrinsics are for " + size_text(want.width_px, want.height_px);
  if (n.format.layout != want.layout)
    return std::string("the stream was negotiated as ") + to_string(n.format.layout) + ", not the requested " +
           to_string(want.layout);
  if (n.max_frame_bytes != 0 && n.max_frame_bytes < want.frame_bytes())
    return "the camera's frames hold at most " + std::to_string(n.max_frame_bytes) +
           " bytes (dwMaxVideoFrameSize), the format needs " + std::to_string(want.frame_bytes()) +
           ": every frame would be dropped as short";
  if (!first_open && n.frame_interval_100ns != negotiated_.frame_interval_100ns)
    return "the camera agreed to " + rate_text(n.frame_interval_100ns) + " this time, " +
           rate_text(negotiated_.frame_interval_100ns) + " when it was first opened";
  return {};
}

void UvcFrameSource::reset_device_clock(std::uint32_t clock_frequency_hz) noexcept {
  // Without dwClockFrequency the PTS cannot be read: every frame is stamped on receipt.
  if (clock_frequency_hz == 0) {
    device_clock_.reset();
  } else {
    device_clock_.emplace(clock_frequency_hz);
  }
  publish_clock_state();
}

double UvcFrameSource::frame_rate_hz() const {
  const std::uint32_t interval =
      negotiated_.frame_interval_100ns != 0 ? negotiated_.frame_interval_100ns : config_.request.frame_interval_100ns;
  return 1e7 / interval;
}

const std::vector<std::string>& UvcFrameSource::truth_channels() const {
  static const std::vector<std::string> kNone;
  return kNone;
}

std::string UvcFrameSource::describe() const {
  std::string text = camera_name(config_.request) + ", " +
                     size_text(config_.request.format.width_px, config_.request.format.height_px) + " " +
                     to_string(config_.request.format.layout) + ", " + rate_text(negotiated_.frame_interval_100ns);
  char detail[160];
  if (negotiated_.clock_frequency_hz != 0) {
    std::snprintf(detail, sizeof detail, ", device clock %.3f MHz", negotiated_.clock_frequency_hz / 1e6);
    text += detail;
  } else {
    text += ", no device clock (stamped on receipt)";
  }
  text += negotiated_.isochronous ? ", isochronous" : ", bulk";
  std::snprintf(detail, sizeof detail, ", depth unit %g mm", static_cast<double>(config_.depth_unit_mm));
  text += detail;
  if (raw_layout()) {
    std::snprintf(detail, sizeof detail, ", decoded on the host at %.3f MHz modulation",
                  config_.raw.modulation_hz / 1e6);
    text += detail;
  }
  return text;
}

// ---- the transport's thread ----

void UvcFrameSource::on_payload(std::span<const std::uint8_t> payload, std::int64_t host_receive_ns) noexcept {
  assembler_.on_payload(payload, host_receive_ns);
  publish_assembly_counters();
}

void UvcFrameSource::on_transport_gap() noexcept {
  assembler_.on_transport_gap();
  publish_assembly_counters();
}

void UvcFrameSource::on_disconnect() noexcept {
  assembler_.on_disconnect();
  publish_assembly_counters();
  faulted_.store(true, std::memory_order_release);
  wakeup_.notify();
}

void UvcFrameSource::on_frame(const AssembledFrame& frame) noexcept {
  // Called from inside the assembler before it begins the next frame: frames_begun is this
  // frame's ordinal, counting the dropped ones.
  const std::uint64_t seq = assembler_.counters().frames_begun;
  std::int64_t capture_ns = frame.first_payload_host_ns;
  bool from_device_clock = false;
  if (device_clock_) {
    if (frame.has_source_clock)
      device_clock_->add_sample(frame.source_clock.source_time_clock_ticks, frame.source_clock_host_ns);
    if (frame.has_presentation_time) {
      const UvcHostTime exposure = device_clock_->to_host(frame.presentation_time_ticks);
      if (exposure.valid) {
        capture_ns = exposure.host_ns;
        from_device_clock = true;
      }
    }
    publish_clock_state();
  }
  (from_device_clock ? stamped_by_device_clock_ : stamped_on_receipt_).fetch_add(1, std::memory_order_relaxed);
  if (have_capture_ && capture_ns <= last_capture_ns_) {
    capture_ns = last_capture_ns_ + 1;
    capture_times_clamped_.fetch_add(1, std::memory_order_relaxed);
  }
  have_capture_ = true;
  last_capture_ns_ = capture_ns;

  Index index = 0;
  if (!free_.try_pop(index)) {
    ring_overruns_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  Slot& slot = slots_[index];
  unpack(frame.bytes, slot);
  if (raw_layout()) {
    slot.raw.seq = seq;
    slot.raw.capture_ns = capture_ns;
  } else {
    slot.frame.seq = seq;
    slot.frame.capture_ns = capture_ns;
  }
  // Before the hand-over (a release): a reader that has this frame sees the counters that include it.
  publish_assembly_counters();
  filled_.try_push(index);  // never full: the ring holds every slot
  wakeup_.notify();
}

void UvcFrameSource::unpack(std::span<const std::uint8_t> bytes, Slot& slot) const noexcept {
  // The assembler hands on only frames of exactly frame_bytes(): every read below is in bounds.
  const std::uint8_t* b = bytes.data();
  const std::size_t n = pixels_;
  switch (config_.request.format.layout) {
    case UvcPixelLayout::kDepthZ16: unpack_plane(b, slot.frame.depth.data(), n); break;
    case UvcPixelLayout::kDepthThenAmplitudeY16:
      unpack_plane(b, slot.frame.depth.data(), n);
      unpack_plane(b + 2 * n, slot.frame.amplitude.data(), n);
      break;
    case UvcPixelLayout::kDepthAmplitudeInterleavedY16:
      for (std::size_t i = 0; i < n; ++i) {
        slot.frame.depth[i] = le16(b + 4 * i);
        slot.frame.amplitude[i] = le16(b + 4 * i + 2);
      }
      break;
    case UvcPixelLayout::kRawCorrelationPlanes16:
      for (std::size_t k = 0; k < 4; ++k) unpack_plane(b + 2 * n * k, slot.raw.samples[k].data(), n);
      break;
  }
}

void UvcFrameSource::publish_assembly_counters() noexcept {
  const auto words = std::bit_cast<std::array<std::uint64_t, kAssemblyWords>>(assembler_.counters());
  for (std::size_t i = 0; i < kAssemblyWords; ++i) assembly_[i].store(words[i], std::memory_order_relaxed);
}

void UvcFrameSource::publish_clock_state() noexcept {
  device_clock_ready_.store(device_clock_ && device_clock_->ready(), std::memory_order_relaxed);
  device_drift_ppm_.store(device_clock_ ? device_clock_->device_drift_ppm() : 0.0, std::memory_order_relaxed);
  device_clock_jitter_rms_ns_.store(device_clock_ ? device_clock_->jitter_rms_ns() : 0.0, std::memory_order_relaxed);
}

// ---- the reader's thread ----

ReadStatus UvcFrameSource::read(Frame& out, std::chrono::nanoseconds timeout) {
  if (out.width != config_.intrinsics.width || out.height != config_.intrinsics.height || out.depth.size() != pixels_ ||
      out.amplitude.size() != pixels_)
    return ReadStatus::kFault;
  const std::int64_t now_ns = monotonic_ns();
  const std::int64_t timeout_ns = std::clamp<std::int64_t>(timeout.count(), 0, kMaxTimeout_ns);
  const std::int64_t deadline_ns = now_ns + timeout_ns;
  Index index = 0;
  for (;;) {
    // The epoch before the flag and the ring: a hand-over after this returns the wait at once.
    const std::uint32_t seen = wakeup_.epoch();
    if (faulted_.load(std::memory_order_acquire)) return ReadStatus::kFault;
    if (filled_.try_pop(index)) break;
    const std::int64_t remaining_ns = deadline_ns - monotonic_ns();
    if (remaining_ns <= 0) return ReadStatus::kTimeout;
    wakeup_.wait_for(seen, remaining_ns);
  }

  Slot& slot = slots_[index];
  if (raw_layout()) {
    // Sizes and modulation were checked at construction: decode() cannot refuse this frame.
    if (!decode(slot.raw, decode_params_, out)) {
      free_.try_push(index);
      return ReadStatus::kFault;
    }
    // The slot stays the reader's while last_raw_phase() points into it.
    if (held_) free_.try_push(*held_);
    held_ = index;
  } else {
    std::copy(slot.frame.depth.begin(), slot.frame.depth.end(), out.depth.begin());
    std::copy(slot.frame.amplitude.begin(), slot.frame.amplitude.end(), out.amplitude.begin());
    out.seq = slot.frame.seq;
    out.capture_ns = slot.frame.capture_ns;
    out.depth_unit_mm = config_.depth_unit_mm;
    free_.try_push(index);
  }
  out.truth_count = 0;
  frames_delivered_.fetch_add(1, std::memory_order_relaxed);
  return ReadStatus::kFrame;
}

const RawPhaseFrame* UvcFrameSource::last_raw_phase() const { return held_ ? &slots_[*held_].raw : nullptr; }

void UvcFrameSource::drain_ring() noexcept {
  Index index = 0;
  while (filled_.try_pop(index)) {
    free_.try_push(index);
    frames_abandoned_.fetch_add(1, std::memory_order_relaxed);
  }
  if (held_) free_.try_push(*held_);
  held_.reset();
}

bool UvcFrameSource::reopen() {
  reopens_.fetch_add(1, std::memory_order_relaxed);
  transport_.stop();
  transport_.close();
  // From here until start() the transport's thread is gone: this thread may touch its state.
  faulted_.store(true, std::memory_order_release);
  drain_ring();
  // The stream was cut: a frame in progress lost its remaining payloads.
  if (assembler_.frame_in_progress()) assembler_.on_transport_gap();
  publish_assembly_counters();

  const auto fail = [this](std::string why) {
    reopen_failures_.fetch_add(1, std::memory_order_relaxed);
    last_open_error_ = camera_name(config_.request) + ": " + std::move(why);
    return false;
  };
  UvcNegotiatedStream negotiated;
  const UvcTransportResult opened = transport_.open(config_.request, negotiated);
  if (!opened.ok()) return fail(transport_failure("open", opened));
  std::string problem = check_negotiated(negotiated, false);
  if (!problem.empty()) {
    transport_.close();
    return fail(std::move(problem));
  }
  reset_device_clock(negotiated.clock_frequency_hz);
  faulted_.store(false, std::memory_order_release);
  const UvcTransportResult started = transport_.start(*this);
  if (!started.ok()) {
    faulted_.store(true, std::memory_order_release);
    transport_.close();
    return fail(transport_failure("start streaming", started));
  }
  last_open_error_.clear();
  return true;
}

UvcFrameSourceCounters UvcFrameSource::counters() const {
  std::array<std::uint64_t, kAssemblyWords> words{};
  for (std::size_t i = 0; i < kAssemblyWords; ++i) words[i] = assembly_[i].load(std::memory_order_relaxed);
  UvcFrameSourceCounters c;
  c.assembly = std::bit_cast<UvcAssemblyCounters>(words);
  c.frames_delivered = frames_delivered_.load(std::memory_order_relaxed);
  c.ring_overruns = ring_overruns_.load(std::memory_order_relaxed);
  c.frames_abandoned = frames_abandoned_.load(std::memory_order_relaxed);
  c.stamped_by_device_clock = stamped_by_device_clock_.load(std::memory_order_relaxed);
  c.stamped_on_receipt = stamped_on_receipt_.load(std::memory_order_relaxed);
  c.capture_times_clamped = capture_times_clamped_.load(std::memory_order_relaxed);
  c.reopens = reopens_.load(std::memory_order_relaxed);
  c.reopen_failures = reopen_failures_.load(std::memory_order_relaxed);
  c.device_clock_ready = device_clock_ready_.load(std::memory_order_relaxed);
  c.device_drift_ppm = device_drift_ppm_.load(std::memory_order_relaxed);
  c.device_clock_jitter_rms_ns = device_clock_jitter_rms_ns_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace respgate::uvc
