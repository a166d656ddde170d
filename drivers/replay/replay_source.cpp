#include "drivers/replay/replay_source.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <utility>

#include "core/tof/tof_decode.hpp"
#include "drivers/clock.hpp"
#include "drivers/replay/file_byte_source.hpp"

namespace respgate {

namespace {

bool same_camera(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy &&
         a.k1 == b.k1 && a.k2 == b.k2 && a.k3 == b.k3 && a.p1 == b.p1 && a.p2 == b.p2;
}

}  // namespace

ReplaySource::ReplaySource(ReplayOptions options) : options_(std::move(options)) {
  if (options_.loops < 0)
    throw std::invalid_argument("replay: loops must be 0 (for ever) or more, got " + std::to_string(options_.loops));
  open_pass();
  truth_channels_ = header_.truth_channels;
  if (truth_channels_.size() > static_cast<std::size_t>(kMaxTruthChannels)) {
    note(0, "the file has " + std::to_string(truth_channels_.size()) + " truth channels; only the first " +
                std::to_string(kMaxTruthChannels) + " are replayed");
    truth_channels_.resize(kMaxTruthChannels);
  }
  for (Frame* f : {&pending_, &incoming_, &ready_}) {
    f->resize(header_.camera.width, header_.camera.height);
    f->depth_unit_mm = header_.depth_unit_mm;
  }
  raw_.resize(header_.camera.width, header_.camera.height);
}

ReplaySource::~ReplaySource() = default;

void ReplaySource::note(std::uint64_t offset, std::string message) {
  // Bounded: a badly damaged file must not grow this without limit over a long soak.
  if (issues_.size() < 10'000) issues_.push_back({offset, std::move(message)});
}

void ReplaySource::open_pass() {
  reader_.reset();
  file_ = std::make_unique<FileByteSource>(options_.path);
  reader_ = std::make_unique<recording::RecordingReader>(*file_);
  reader_->set_issue_handler([this](const recording::ReadIssue& issue) { note(issue.offset, issue.message); });
  if (!reader_->open()) throw std::runtime_error("replay of \"" + options_.path + "\" refused: " + reader_->error());
  if (loops_completed_ == 0 && !delivered_any_) {
    header_ = reader_->header();
  } else if (!same_camera(header_.camera, reader_->header().camera)) {
    throw std::runtime_error("replay of \"" + options_.path + "\": the file changed between passes");
  }
  pass_has_frames_ = false;
  have_pending_ = false;
  have_truth_ = false;
}

std::string ReplaySource::describe() const {
  std::string d = "replay of " + options_.path + " (" + std::to_string(header_.camera.width) + "x" +
                  std::to_string(header_.camera.height) + ", recorded from " + header_.source.kind;
  if (!header_.room_id.empty()) d += " in " + header_.room_id;
  d += options_.realtime_pacing ? ", real-time pacing" : ", as fast as possible";
  if (options_.loops != 1)
    d += options_.loops == 0 ? ", looped for ever" : ", " + std::to_string(options_.loops) + " passes";
  return d + ")";
}

bool ReplaySource::decode_next(Frame& dst) {
  recording::RecordView record;
  while (reader_->next(record)) {
    const auto type = static_cast<recording::RecordType>(record.type);
    Kind kind = Kind::kUnknown;
    if (type == recording::RecordType::kFrame) kind = Kind::kFrames;
    if (type == recording::RecordType::kRawPhase) kind = Kind::kRawPhase;
    if (type == recording::RecordType::kTruth) {
      if (!recording::decode_truth(record, reader_->limits(), truth_, decode_error_)) {
        note(record.offset, "TRUTH record skipped: " + decode_error_);
        continue;
      }
      if (have_pending_ && truth_.seq == pending_.seq) {
        pending_.truth_count = static_cast<int>(std::min<std::uint32_t>(truth_.count, kMaxTruthChannels));
        std::copy_n(truth_.values.begin(), pending_.truth_count, pending_.truth.begin());
      } else {
        have_truth_ = true;  // before its FRAME: attached when that frame comes
      }
      continue;
    }
    if (kind == Kind::kUnknown) continue;  // EVENT, SIGNALS and unknown types carry no frame
    if (kind_ == Kind::kUnknown) kind_ = kind;
    if (kind != kind_) continue;  // a file of both: the kind met first is replayed

    bool ok = false;
    if (kind == Kind::kFrames) {
      ok = recording::decode_frame(record, reader_->limits(), header_.depth_unit_mm, incoming_, decode_error_);
    } else if (recording::decode_raw_phase(record, reader_->limits(), raw_, decode_error_)) {
      raw_.modulation_hz = header_.modulation_hz.value_or(raw_.modulation_hz);
      TofDecodeParams params;
      params.depth_unit_mm = header_.depth_unit_mm;
      ok = decode(raw_, params, incoming_);
      if (!ok) decode_error_ = "the raw samples cannot be decoded";
    }
    if (!ok) {
      note(record.offset, std::string(recording::record_type_name(record.type)) + " record skipped: " + decode_error_);
      continue;
    }
    if (incoming_.width != header_.camera.width || incoming_.height != header_.camera.height) {
      note(record.offset, "frame of " + std::to_string(incoming_.width) + "x" + std::to_string(incoming_.height) +
                              " skipped: the session header says " + std::to_string(header_.camera.width) + "x" +
                              std::to_string(header_.camera.height));
      incoming_.resize(header_.camera.width, header_.camera.height);
      continue;
    }
    const std::int64_t t_ns = record.t_ns;
    if (pass_has_frames_ && (t_ns <= pass_last_t_ns_ || incoming_.seq <= pass_last_seq_)) {
      note(record.offset,
           "frame seq " + std::to_string(incoming_.seq) + " skipped: its time or sequence number goes back");
      continue;
    }
    if (!pass_has_frames_) {
      pass_has_frames_ = true;
      pass_first_seq_ = incoming_.seq;
      pass_first_t_ns_ = t_ns;
    }
    pass_last_seq_ = incoming_.seq;
    pass_last_t_ns_ = t_ns;
    incoming_.capture_ns = t_ns;
    incoming_.depth_unit_mm = header_.depth_unit_mm;
    incoming_.truth_count = 0;
    if (have_truth_ && truth_.seq == incoming_.seq) {
      incoming_.truth_count = static_cast<int>(std::min<std::uint32_t>(truth_.count, kMaxTruthChannels));
      std::copy_n(truth_.values.begin(), incoming_.truth_count, incoming_.truth.begin());
    }
    have_truth_ = false;
    // The previous frame is complete now (its TRUTH, if any, came before this one).
    const bool deliver = have_pending_;
    if (deliver) std::swap(dst, pending_);
    std::swap(pending_, incoming_);
    have_pending_ = true;
    if (deliver) return true;
  }
  if (!file_->error().empty()) note(0, file_->error());
  if (!have_pending_) return false;
  std::swap(dst, pending_);
  have_pending_ = false;
  return true;
}

ReadStatus ReplaySource::read(Frame& out, std::chrono::nanoseconds timeout) {
  if (out.width != header_.camera.width || out.height != header_.camera.height ||
      out.pixel_count() != ready_.pixel_count())
    return ReadStatus::kFault;
  while (!have_ready_) {
    if (decode_next(ready_)) {
      // Continue the previous passes' seq and time.
      ready_.seq += seq_offset_;
      ready_.capture_ns += t_offset_ns_;
      have_ready_ = true;
      break;
    }
    // End of this pass.
    const bool more = options_.loops == 0 || loops_completed_ + 1 < options_.loops;
    if (!pass_has_frames_) {
      if (loops_completed_ == 0 && frames_delivered_ == 0) note(0, "the file holds no frames");
      return ReadStatus::kEnd;
    }
    ++loops_completed_;
    if (!more) return ReadStatus::kEnd;
    const auto period_ns = static_cast<std::int64_t>(1e9 / std::max(1e-3, header_.frame_rate_hz));
    seq_offset_ += pass_last_seq_ - pass_first_seq_ + 1;
    t_offset_ns_ += pass_last_t_ns_ - pass_first_t_ns_ + period_ns;
    // The next pass's first frame: seq last + 1, time last + one period.
    open_pass();
  }
  if (options_.realtime_pacing) {
    const std::int64_t now = monotonic_ns();
    if (!delivered_any_) {
      wall_start_ns_ = now;
      first_t_ns_ = ready_.capture_ns;
    }
    const std::int64_t due = wall_start_ns_ + (ready_.capture_ns - first_t_ns_);
    if (due - now > timeout.count()) {
      sleep_until_ns(now + timeout.count());
      return ReadStatus::kTimeout;
    }
    sleep_until_ns(due);
  }
  std::swap(out, ready_);
  have_ready_ = false;
  delivered_any_ = true;
  ++frames_delivered_;
  return ReadStatus::kFrame;
}

}  // namespace respgate
