#pragma once
// A recorded session (.rgrec, core/recording/) as a FrameSource: respgated runs it instead of
// a camera, respgatectl replay runs it offline. Frames come out exactly as recorded (depth,
// amplitude, seq, t_ns as capture_ns, truth channels); a file of RAW_PHASE records is decoded
// with core/tof/tof_decode. Damaged parts of the file are skipped and listed in issues(), each
// with its byte offset; a file whose header is unusable is refused by the constructor.
//
// Pacing: with realtime_pacing, frames are due at their recorded intervals (a recorded gap
// gives kTimeout, as the camera did); without, read() returns the next frame at once.
// Loops: the file is played `loops` times (0: for ever); each pass continues seq and the
// timestamps where the previous one ended (one frame period later), so the pipeline sees one
// long session, never time going backwards.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera/raw_phase_frame.hpp"
#include "core/recording/recording_reader.hpp"
#include "drivers/frame_source.hpp"

namespace respgate {

class FileByteSource;

struct ReplayOptions {
  std::string path;
  bool realtime_pacing = true;
  int loops = 1;  // 0: for ever
};

class ReplaySource final : public FrameSource {
 public:
  // Throws std::runtime_error with the path, byte offset and reason when the file cannot be
  // opened or its header is unusable. options.loops >= 0 is a precondition (std::invalid_argument):
  // the callers' own checks refuse a negative count first (source.replay_loops, --replay-loops,
  // respgatectl replay --loops).
  explicit ReplaySource(ReplayOptions options);
  ~ReplaySource() override;
  ReplaySource(const ReplaySource&) = delete;
  ReplaySource& operator=(const ReplaySource&) = delete;

  [[nodiscard]] const CameraIntrinsics& intrinsics() const override { return header_.camera; }
  [[nodiscard]] double frame_rate_hz() const override { return header_.frame_rate_hz; }
  [[nodiscard]] float depth_unit_mm() const override { return header_.depth_unit_mm; }
  [[nodiscard]] const std::vector<std::string>& truth_channels() const override { return truth_channels_; }
  [[nodiscard]] std::string describe() const override;
  ReadStatus read(Frame& out, std::chrono::nanoseconds timeout) override;

  [[nodiscard]] const recording::SessionHeader& header() const { return header_; }
  // Problems met in the file so far (all passes), each with its byte offset.
  [[nodiscard]] const std::vector<recording::ReadIssue>& issues() const { return issues_; }
  [[nodiscard]] std::uint64_t frames_delivered() const { return frames_delivered_; }
  [[nodiscard]] int loops_completed() const { return loops_completed_; }
  // How far the current pass has read into the file, bytes (progress reports).
  [[nodiscard]] std::uint64_t pass_position_bytes() const { return reader_ ? reader_->position() : 0; }

 private:
  void open_pass();
  bool decode_next(Frame& dst);  // the next frame of this pass into dst; false at its end
  void note(std::uint64_t offset, std::string message);

  ReplayOptions options_;
  recording::SessionHeader header_;
  std::vector<std::string> truth_channels_;
  std::unique_ptr<FileByteSource> file_;
  std::unique_ptr<recording::RecordingReader> reader_;
  std::vector<recording::ReadIssue> issues_;

  enum class Kind { kUnknown, kFrames, kRawPhase };
  Kind kind_ = Kind::kUnknown;
  Frame pending_, incoming_, ready_;  // decoded frames waiting for their TRUTH / their due time
  bool have_pending_ = false, have_ready_ = false;
  RawPhaseFrame raw_;
  recording::TruthValues truth_;  // a TRUTH record met before its FRAME
  bool have_truth_ = false;
  std::string decode_error_;

  // Continuity across passes.
  std::uint64_t seq_offset_ = 0;
  std::int64_t t_offset_ns_ = 0;
  bool pass_has_frames_ = false;
  std::uint64_t pass_first_seq_ = 0, pass_last_seq_ = 0;
  std::int64_t pass_first_t_ns_ = 0, pass_last_t_ns_ = 0;
  bool delivered_any_ = false;
  int loops_completed_ = 0;
  std::uint64_t frames_delivered_ = 0;

  // Real-time pacing: wall clock of the first frame and its recorded time.
  std::int64_t wall_start_ns_ = 0;
  std::int64_t first_t_ns_ = 0;
};

}  // namespace respgate
