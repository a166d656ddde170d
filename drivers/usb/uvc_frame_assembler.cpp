#include "drivers/usb/uvc_frame_assembler.hpp"

#include <cstring>
#include <stdexcept>

namespace respgate::uvc {

std::uint64_t UvcAssemblyCounters::frames_dropped_total() const {
  std::uint64_t total = 0;
  for (std::uint64_t n : frames_dropped) total += n;
  return total;
}

std::uint64_t UvcAssemblyCounters::invalid_payloads_total() const {
  std::uint64_t total = 0;
  for (std::uint64_t n : invalid_payloads) total += n;
  return total;
}

UvcFrameAssembler::UvcFrameAssembler(UvcFrameFormat format, AssembledFrameSink& sink, UvcHeaderPolicy header_policy)
    : format_(format), frame_bytes_(format.frame_bytes()), sink_(sink), header_policy_(header_policy) {
  if (frame_bytes_ == 0) throw std::invalid_argument("UvcFrameAssembler: the frame format has no pixels");
  buffer_ = std::make_unique<std::uint8_t[]>(frame_bytes_);
  frame_.format = format_;
}

UvcPayloadStatus UvcFrameAssembler::on_payload(std::span<const std::uint8_t> payload,
                                               std::int64_t host_receive_ns) noexcept {
  ++counters_.payloads;
  const UvcPayload parsed = parse_uvc_payload(payload, header_policy_);
  if (parsed.status == UvcPayloadStatus::kEmptyTransfer) {
    // Nothing was sent (an idle isochronous interval): no data lost, the frame carries on.
    ++counters_.empty_transfers;
  } else if (!parsed.ok()) {
    on_invalid_payload(parsed.status);
  } else if (parsed.still_image) {
    // Still images (method 2/3 capture) are not requested; they are not part of the video frame.
    ++counters_.still_image_payloads_ignored;
  } else {
    on_valid_payload(parsed, host_receive_ns);
  }
  return parsed.status;
}

void UvcFrameAssembler::on_valid_payload(const UvcPayload& payload, std::int64_t host_receive_ns) noexcept {
  if (state_ != State::kIdle && payload.frame_id != current_frame_id_) {
    // The next frame has begun. Without EOF, a frame that has all its bytes is whole.
    if (state_ == State::kAssembling) {
      if (filled_bytes_ == frame_bytes_) {
        complete_frame(false);
      } else {
        drop_frame(FrameDropReason::kIncomplete);
      }
    }
    state_ = State::kIdle;
  }
  if (state_ == State::kDiscarding) {
    ++counters_.payloads_discarded;
    if (payload.end_of_frame) state_ = State::kIdle;
    return;
  }
  if (state_ == State::kIdle) begin_frame(payload, host_receive_ns);
  append(payload, host_receive_ns);
}

void UvcFrameAssembler::begin_frame(const UvcPayload& payload, std::int64_t host_receive_ns) noexcept {
  ++counters_.frames_begun;
  state_ = State::kAssembling;
  current_frame_id_ = payload.frame_id;
  filled_bytes_ = 0;
  frame_.frame_id = payload.frame_id;
  frame_.has_presentation_time = false;
  frame_.presentation_time_ticks = 0;
  frame_.has_source_clock = false;
  frame_.source_clock = {};
  frame_.source_clock_host_ns = 0;
  frame_.first_payload_host_ns = host_receive_ns;
  frame_.last_payload_host_ns = host_receive_ns;
}

void UvcFrameAssembler::append(const UvcPayload& payload, std::int64_t host_receive_ns) noexcept {
  if (payload.error) {
    drop_frame(FrameDropReason::kErrorBit);
  } else if (payload.data.size() > frame_bytes_ - filled_bytes_) {
    drop_frame(FrameDropReason::kOversized);
  } else {
    if (!payload.data.empty()) std::memcpy(buffer_.get() + filled_bytes_, payload.data.data(), payload.data.size());
    filled_bytes_ += payload.data.size();
    frame_.last_payload_host_ns = host_receive_ns;
    if (payload.has_presentation_time && !frame_.has_presentation_time) {
      frame_.has_presentation_time = true;
      frame_.presentation_time_ticks = payload.presentation_time_ticks;
    }
    if (payload.has_source_clock) {
      frame_.has_source_clock = true;
      frame_.source_clock = payload.source_clock;
      frame_.source_clock_host_ns = host_receive_ns;
    }
    if (payload.end_of_frame) {
      if (filled_bytes_ == frame_bytes_) {
        complete_frame(true);
      } else {
        drop_frame(FrameDropReason::kShort);
      }
    }
  }
  // EOF ends the frame whatever became of it: the next payload begins a new one.
  if (payload.end_of_frame) state_ = State::kIdle;
}

void UvcFrameAssembler::complete_frame(bool ended_by_end_of_frame) noexcept {
  frame_.bytes = std::span<const std::uint8_t>(buffer_.get(), frame_bytes_);
  frame_.ended_by_end_of_frame = ended_by_end_of_frame;
  frame_.sequence = counters_.frames_completed;
  ++counters_.frames_completed;
  state_ = State::kIdle;
  sink_.on_frame(frame_);
}

void UvcFrameAssembler::drop_frame(FrameDropReason reason) noexcept {
  ++counters_.frames_dropped[static_cast<std::size_t>(reason)];
  state_ = State::kDiscarding;
}

void UvcFrameAssembler::on_invalid_payload(UvcPayloadStatus status) noexcept {
  ++counters_.invalid_payloads[static_cast<std::size_t>(status)];
  // The header could not be read, so neither its frame id nor its bytes are known: the frame in
  // progress has lost data.
  if (state_ == State::kAssembling) drop_frame(FrameDropReason::kInvalidPayload);
}

void UvcFrameAssembler::on_transport_gap() noexcept {
  ++counters_.transport_gaps;
  if (state_ == State::kAssembling) drop_frame(FrameDropReason::kTransportGap);
}

void UvcFrameAssembler::on_disconnect() noexcept {
  ++counters_.disconnects;
  if (state_ == State::kAssembling) drop_frame(FrameDropReason::kDisconnect);
  // A device that comes back starts its stream afresh: nothing of the old frame is waited for.
  state_ = State::kIdle;
}

const char* to_string(FrameDropReason reason) noexcept {
  switch (reason) {
    case FrameDropReason::kIncomplete: return "incomplete (next frame began early)";
    case FrameDropReason::kShort: return "short (end of frame before all bytes)";
    case FrameDropReason::kOversized: return "oversized (more bytes than the format)";
    case FrameDropReason::kErrorBit: return "error bit set by the camera";
    case FrameDropReason::kInvalidPayload: return "invalid payload header during the frame";
    case FrameDropReason::kTransportGap: return "transport stall or timeout";
    case FrameDropReason::kDisconnect: return "device disconnected";
  }
  return "unknown drop reason";
}

}  // namespace respgate::uvc
