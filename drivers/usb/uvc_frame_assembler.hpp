#pragma once
// Puts UVC payloads together into whole frames (UVC 1.5, 2.4.3.3): the frame id bit (FID)
// toggles when a frame begins, the end-of-frame bit (EOF) marks its last payload. A frame is
// handed on only when it has exactly the byte count of its format and no payload reported an
// error; every other frame is dropped and counted by its reason. One buffer of the frame's size
// is allocated at construction; on_payload() allocates nothing, locks nothing, throws nothing.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "drivers/usb/uvc_frame_format.hpp"
#include "drivers/usb/uvc_payload.hpp"

namespace respgate::uvc {

struct AssembledFrame {
  std::span<const std::uint8_t> bytes;  // exactly format.frame_bytes(); valid during on_frame() only
  UvcFrameFormat format;
  std::uint64_t sequence = 0;  // counts completed frames, from 0
  bool frame_id = false;
  bool ended_by_end_of_frame = false;  // false: completed by the next frame's FID toggle
  // The first PTS of the frame (exposure start, device ticks), when any payload carried one.
  bool has_presentation_time = false;
  std::uint32_t presentation_time_ticks = 0;
  // The last SCR of the frame, and when the payload that carried it arrived: a (device, host)
  // pair for the clock mapping.
  bool has_source_clock = false;
  UvcSourceClock source_clock;
  std::int64_t source_clock_host_ns = 0;
  std::int64_t first_payload_host_ns = 0;
  std::int64_t last_payload_host_ns = 0;
};

// Receives completed frames, synchronously from on_payload(): must not block, must copy what it
// keeps (the bytes are overwritten by the next frame).
class AssembledFrameSink {
 public:
  virtual ~AssembledFrameSink() = default;
  virtual void on_frame(const AssembledFrame& frame) = 0;
};

// Why a frame was not handed on. Every frame that was begun ends either completed or in exactly
// one of these.
enum class FrameDropReason : std::uint8_t {
  kIncomplete,      // FID toggled (the next frame began) before it had all its bytes
  kShort,           // EOF with fewer bytes than the format's
  kOversized,       // more bytes than the format's (nothing is written beyond the buffer)
  kErrorBit,        // a payload of the frame had the ERR bit set
  kInvalidPayload,  // a payload whose header could not be parsed arrived during the frame
  kTransportGap,    // the transport reported a stall or timeout during the frame
  kDisconnect,      // the device went away during the frame
};
inline constexpr std::size_t kFrameDropReasonCount = 7;

struct UvcAssemblyCounters {
  std::uint64_t payloads = 0;  // every call to on_payload(), empty transfers included
  std::uint64_t empty_transfers = 0;
  std::uint64_t invalid_payloads[kUvcPayloadStatusCount] = {};  // by parse status (kOk stays 0)
  std::uint64_t still_image_payloads_ignored = 0;
  std::uint64_t payloads_discarded = 0;  // valid payloads of a frame already dropped
  std::uint64_t frames_begun = 0;
  std::uint64_t frames_completed = 0;
  std::uint64_t frames_dropped[kFrameDropReasonCount] = {};
  std::uint64_t transport_gaps = 0;
  std::uint64_t disconnects = 0;

  [[nodiscard]] std::uint64_t dropped(FrameDropReason reason) const {
    return frames_dropped[static_cast<std::size_t>(reason)];
  }
  [[nodiscard]] std::uint64_t invalid(UvcPayloadStatus status) const {
    return invalid_payloads[static_cast<std::size_t>(status)];
  }
  [[nodiscard]] std::uint64_t frames_dropped_total() const;
  [[nodiscard]] std::uint64_t invalid_payloads_total() const;
};

class UvcFrameAssembler {
 public:
  UvcFrameAssembler(UvcFrameFormat format, AssembledFrameSink& sink,
                    UvcHeaderPolicy header_policy = UvcHeaderPolicy::kAcceptExtension);

  // One payload as received (a packet's actual bytes), with the host's monotonic receive time.
  // Returns the parse status; completions and drops show in the sink and the counters.
  UvcPayloadStatus on_payload(std::span<const std::uint8_t> payload, std::int64_t host_receive_ns) noexcept;
  // The transport stalled or timed out: a frame in progress has lost payloads and is dropped.
  void on_transport_gap() noexcept;
  // The device went away: a frame in progress is dropped; the next payload may begin a frame.
  void on_disconnect() noexcept;

  [[nodiscard]] const UvcAssemblyCounters& counters() const { return counters_; }
  [[nodiscard]] const UvcFrameFormat& format() const { return format_; }
  [[nodiscard]] bool frame_in_progress() const { return state_ == State::kAssembling; }

 private:
  enum class State : std::uint8_t {
    kIdle,        // between frames: the next valid payload begins one
    kAssembling,  // a frame is being filled
    kDiscarding,  // the frame was dropped: its remaining payloads are skipped until EOF or FID toggle
  };

  void begin_frame(const UvcPayload& payload, std::int64_t host_receive_ns) noexcept;
  void append(const UvcPayload& payload, std::int64_t host_receive_ns) noexcept;
  void complete_frame(bool ended_by_end_of_frame) noexcept;
  void drop_frame(FrameDropReason reason) noexcept;
  void on_valid_payload(const UvcPayload& payload, std::int64_t host_receive_ns) noexcept;
  void on_invalid_payload(UvcPayloadStatus status) noexcept;

  UvcFrameFormat format_;
  std::size_t frame_bytes_;
  std::unique_ptr<std::uint8_t[]> buffer_;
  AssembledFrameSink& sink_;
  UvcHeaderPolicy header_policy_;
  State state_ = State::kIdle;
  bool current_frame_id_ = false;  // of the frame being assembled or discarded
  std::size_t filled_bytes_ = 0;
  AssembledFrame frame_;  // the metadata of the frame being assembled
  UvcAssemblyCounters counters_;
};

[[nodiscard]] const char* to_string(FrameDropReason reason) noexcept;

}  // namespace respgate::uvc
