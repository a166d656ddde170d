#pragma once
// A UVC ToF camera as a FrameSource, on any UvcTransport (libusb on a device, a fake in tests).
//
// Threads. The transport's thread calls this source as its UvcStreamListener: each payload goes
// into a UvcFrameAssembler; a completed frame is stamped (capture_ns, seq), unpacked from its
// little-endian bytes into a free slot of a ring of kRingSlots preallocated slots, handed over
// through an SPSC ring (core/rt/spsc_ring.hpp) and the reader woken (drivers/wakeup.hpp). The
// reader's thread (respgated's acquisition) calls read(), reopen() and last_raw_phase(). Neither
// side allocates, locks, logs or throws per payload or per read; the transport thread only
// copies (the ToF decode of raw samples, the one costly step, runs in read()).
//
// Pixels, by the format's layout:
//   kDepthZ16                      Frame::depth; Frame::amplitude is amplitude_without_y16 at
//                                  every pixel (see UvcFrameSourceConfig)
//   kDepthThenAmplitudeY16,
//   kDepthAmplitudeInterleavedY16  Frame::depth and Frame::amplitude as sent
//   kRawCorrelationPlanes16        a RawPhaseFrame (last_raw_phase()), decoded by core/tof into
//                                  Frame::depth and Frame::amplitude
//
// Times. capture_ns is the frame's PTS (exposure start) on CLOCK_MONOTONIC through a
// UvcDeviceClock fed with one (SCR, host receive time) sample per completed frame, once the
// clock has its 8 samples and when the frame has a PTS; otherwise it is the host receive time of
// the frame's first payload (later than the exposure by the exposure, readout and transfer:
// milliseconds to tens of milliseconds). It never goes backwards: a frame stamped before its
// predecessor (the switch from receive times to the device clock, a jump of the fit) gets the
// predecessor's time + 1 ns, counted. seq is the assembler's count of frames begun, from 1: a
// frame dropped for any reason (assembly, ring overrun) leaves a gap; frames the camera never
// began sending (during a disconnect) leave none. seq goes on across reopen(); the device clock starts
// afresh there (a camera that comes back restarts its counter).
//
// Ring overruns (the reader holds every slot): the NEWEST frame is dropped and counted. Only the
// reader may take filled slots back; dropping the oldest would take back a slot the reader may be
// popping at that moment (a lock or a compare-and-swap protocol on the payload path), and it
// buys little: the reader is respgated's acquisition thread, which blocks in read() and copies
// each frame on at once, so the ring fills only if that thread is held off for kRingSlots frame
// periods, and then the frames kept are a contiguous run ending in a seq gap.
//
// Faults. on_disconnect() (the device went away) drops a frame in progress (never delivered)
// and makes read() return kFault at once, waking a reader that waits, and every read() after it,
// until a reopen() succeeds. reopen() is stop() + close(), then open() + start(); it adds no wait
// of its own to the transport's calls (the 100 ms bound of FrameSource::reopen() is theirs).
#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/camera/raw_phase_frame.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/tof/tof_decode.hpp"
#include "drivers/frame_source.hpp"
#include "drivers/usb/uvc_clock.hpp"
#include "drivers/usb/uvc_frame_assembler.hpp"
#include "drivers/usb/uvc_transport.hpp"
#include "drivers/wakeup.hpp"

namespace respgate::uvc {

// The ToF decode of a camera that sends raw correlation samples (kRawCorrelationPlanes16).
struct UvcRawDecodeConfig {
  double modulation_hz = 20e6;  // not in the stream: the camera's setting
  // A pixel with any sample >= this is saturated: depth 0, amplitude 0.
  std::uint16_t saturation_level = 65535;
  // Pixels whose decoded amplitude is below this get depth 0.
  double min_amplitude = 0.0;
};

struct UvcFrameSourceConfig {
  UvcStreamRequest request;     // device, format (size and layout), rate
  CameraIntrinsics intrinsics;  // of this camera at the request's size
  // The value of one Z16 LSB, or of Frame::depth as the raw decode writes it.
  float depth_unit_mm = 1.0f;
  // Frame::amplitude of a camera that sends depth alone (kDepthZ16). Not 0: every consumer of
  // amplitude reads it as a measurement, and the pipeline refuses pixels darker than its
  // min_amplitude (40), so 0 would make every pixel invalid. 3000 is the noise model's default
  // reference amplitude (core/filters/noise_model.hpp): the amplitude-adaptive filters then
  // assume the reference noise everywhere, and the couch detection weighs every pixel alike. A
  // Z16 camera marks its invalid pixels with depth 0, which still holds.
  std::uint16_t amplitude_without_y16 = 3000;
  UvcRawDecodeConfig raw;  // kRawCorrelationPlanes16 only
  UvcHeaderPolicy header_policy = UvcHeaderPolicy::kAcceptExtension;
};

struct UvcFrameSourceCounters {
  UvcAssemblyCounters assembly;               // payloads, frames begun, completed, dropped by reason
  std::uint64_t frames_delivered = 0;         // read() returned kFrame
  std::uint64_t ring_overruns = 0;            // completed frames dropped: the reader held every slot
  std::uint64_t frames_abandoned = 0;         // completed, still in the ring at a fault or reopen()
  std::uint64_t stamped_by_device_clock = 0;  // capture_ns from the PTS
  std::uint64_t stamped_on_receipt = 0;       // capture_ns from the first payload's receive time
  std::uint64_t capture_times_clamped = 0;    // moved to predecessor + 1 ns
  std::uint64_t reopens = 0;                  // reopen() calls
  std::uint64_t reopen_failures = 0;          // of which returned false
  bool device_clock_ready = false;
  double device_drift_ppm = 0.0;  // UvcDeviceClock::device_drift_ppm()
  double device_clock_jitter_rms_ns = 0.0;
};

class UvcFrameSource final : public FrameSource, public UvcStreamListener {
 public:
  static constexpr std::size_t kRingSlots = 4;

  // Opens the transport, checks what it negotiated and starts the stream. Throws
  // std::invalid_argument for a configuration the caller should have refused (no pixels,
  // intrinsics of another size than the request, a depth unit or modulation frequency that is
  // not positive), std::runtime_error naming the camera when it cannot be opened or started, or
  // when it agreed to another size, layout or a frame smaller than the format's. The transport
  // must outlive the source (the first form).
  UvcFrameSource(UvcTransport& transport, const UvcFrameSourceConfig& config);
  UvcFrameSource(std::unique_ptr<UvcTransport> transport, const UvcFrameSourceConfig& config);
  ~UvcFrameSource() override;  // stops and closes the transport
  UvcFrameSource(const UvcFrameSource&) = delete;
  UvcFrameSource& operator=(const UvcFrameSource&) = delete;

  [[nodiscard]] const CameraIntrinsics& intrinsics() const override { return config_.intrinsics; }
  // The rate the camera agreed to at the first open (a reopen must agree to the same).
  [[nodiscard]] double frame_rate_hz() const override;
  [[nodiscard]] float depth_unit_mm() const override { return config_.depth_unit_mm; }
  [[nodiscard]] const std::vector<std::string>& truth_channels() const override;
  // VID:PID, serial, size and layout, rate, device clock, endpoint type.
  [[nodiscard]] std::string describe() const override;
  // The oldest frame in the ring, or a wait on the Wakeup for the next (bounded by timeout):
  // kFrame, kTimeout (nothing within the timeout; never earlier), kFault (faulted, see above,
  // or out not sized to intrinsics()). Frames still in the ring when the source faults are not
  // delivered: they belong to a stream that ended.
  ReadStatus read(Frame& out, std::chrono::nanoseconds timeout) override;
  // stop() + close(), then open() + start(). False (and faulted) while the camera cannot be
  // opened, when it agrees to another format or rate than the first time, or when it cannot be
  // started; last_open_error() says why. A frame in progress at the reopen is dropped as a
  // transport gap; the first frame after it may be lost if the camera resumes inside one.
  bool reopen() override;

  // With kRawCorrelationPlanes16: the raw samples of the newest frame read() returned, until
  // read() returns the next one (the reader holds its slot meanwhile); nullptr before the first
  // frame, after reopen(), and for the other layouts. Reader's thread only.
  [[nodiscard]] const RawPhaseFrame* last_raw_phase() const;
  // Any thread. Each value is exact; values taken while the stream runs may be from moments a
  // payload apart.
  [[nodiscard]] UvcFrameSourceCounters counters() const;
  [[nodiscard]] const UvcNegotiatedStream& negotiated() const { return negotiated_; }
  // Why the last reopen() returned false ("" if it did not). Reader's thread only.
  [[nodiscard]] const std::string& last_open_error() const { return last_open_error_; }

  // UvcStreamListener: the transport's thread, one call at a time (a test may play the transport
  // on its own thread while the transport plays nothing).
  void on_payload(std::span<const std::uint8_t> payload, std::int64_t host_receive_ns) noexcept override;
  void on_transport_gap() noexcept override;
  void on_disconnect() noexcept override;

 private:
  using Index = std::uint32_t;
  struct Slot {
    Frame frame;        // depth layouts
    RawPhaseFrame raw;  // kRawCorrelationPlanes16
  };
  // Receives the assembler's completed frames, on the transport's thread.
  class Sink final : public AssembledFrameSink {
   public:
    explicit Sink(UvcFrameSource& source) : source_(source) {}
    void on_frame(const AssembledFrame& frame) noexcept override { source_.on_frame(frame); }

   private:
    UvcFrameSource& source_;
  };
  static constexpr std::size_t kAssemblyWords = sizeof(UvcAssemblyCounters) / sizeof(std::uint64_t);

  UvcFrameSource(UvcTransport& transport, std::unique_ptr<UvcTransport>&& owned, const UvcFrameSourceConfig& config);
  void on_frame(const AssembledFrame& frame) noexcept;
  void unpack(std::span<const std::uint8_t> bytes, Slot& slot) const noexcept;
  void publish_assembly_counters() noexcept;
  void publish_clock_state() noexcept;
  void reset_device_clock(std::uint32_t clock_frequency_hz) noexcept;
  void drain_ring() noexcept;
  [[nodiscard]] std::string check_negotiated(const UvcNegotiatedStream& negotiated, bool first_open) const;
  [[nodiscard]] bool raw_layout() const;

  std::unique_ptr<UvcTransport> owned_transport_;
  UvcTransport& transport_;
  UvcFrameSourceConfig config_;
  TofDecodeParams decode_params_;
  std::size_t pixels_;
  UvcNegotiatedStream negotiated_;  // of the first open; a reopen must agree to the same

  // Transport thread's (reopen() touches them only while the transport is stopped).
  Sink sink_{*this};
  UvcFrameAssembler assembler_;
  std::optional<UvcDeviceClock> device_clock_;  // none when the camera gives no clock frequency
  bool have_capture_ = false;
  std::int64_t last_capture_ns_ = 0;

  // The ring: slots handed out by index, free ones reader -> transport, filled ones back.
  std::unique_ptr<Slot[]> slots_;
  SpscRing<Index, kRingSlots> free_;
  SpscRing<Index, kRingSlots> filled_;
  Wakeup wakeup_;
  std::atomic<bool> faulted_{false};

  // Reader's thread.
  std::optional<Index> held_;  // raw layout: the slot of last_raw_phase()
  std::string last_open_error_;

  // Counters, written by one thread each, read by any.
  std::array<std::atomic<std::uint64_t>, kAssemblyWords> assembly_{};
  std::atomic<std::uint64_t> frames_delivered_{0}, ring_overruns_{0}, frames_abandoned_{0}, stamped_by_device_clock_{0},
      stamped_on_receipt_{0}, capture_times_clamped_{0}, reopens_{0}, reopen_failures_{0};
  std::atomic<bool> device_clock_ready_{false};
  std::atomic<double> device_drift_ppm_{0.0}, device_clock_jitter_rms_ns_{0.0};
};

}  // namespace respgate::uvc
