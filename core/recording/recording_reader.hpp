#pragma once
// Reads a session recording (recording_format.hpp) from any ByteSource, record by record.
// Robust against what power cuts, bad disks and other writers produce:
// - a bad magic, header CRC, JSON or version is an error from open(), with its byte offset;
// - a record whose CRC does not match, whose length is over a limit, that is cut off at the
//   end of the file, or whose flags are not 0 is reported (ReadIssue, with the byte offset of
//   its sync word) and skipped, and the reader resynchronises on the next sync word;
// - garbage between records is reported once per run of garbage and skipped;
// - records of unknown types are skipped by their length;
// - nothing is allocated by a length field before it has been checked against ReaderLimits.
// The reader's buffer grows to the largest record it has read and is reused after that.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera/frame.hpp"
#include "core/camera/raw_phase_frame.hpp"
#include "core/recording/recording_format.hpp"

namespace respgate::recording {

// Where the bytes come from (a file in drivers/, a memory buffer in tests).
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  // Up to size bytes into dst; returns how many (0: end of data). May return fewer than
  // asked before the end.
  virtual std::size_t read(std::uint8_t* dst, std::size_t size) = 0;
};

class MemoryByteSource final : public ByteSource {
 public:
  explicit MemoryByteSource(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::size_t read(std::uint8_t* dst, std::size_t size) override;

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t position_ = 0;
};

struct ReadIssue {
  std::uint64_t offset = 0;  // byte offset in the file where the problem starts
  std::string message;       // e.g. "record CRC mismatch (type FRAME, 80016 bytes)"
};

// One record as read; payload points into the reader's buffer and is valid until the next
// call of next().
struct RecordView {
  std::uint64_t offset = 0;  // of the sync word
  std::uint16_t type = 0;
  std::uint16_t flags = 0;
  std::int64_t t_ns = 0;
  std::span<const std::uint8_t> payload;
};

class RecordingReader {
 public:
  explicit RecordingReader(ByteSource& source, ReaderLimits limits = {});

  // Reads and checks the file header. On failure returns false and error() says why, with the
  // byte offset; next() then returns false.
  bool open();
  [[nodiscard]] const SessionHeader& header() const { return header_; }
  [[nodiscard]] const std::string& error() const { return error_; }

  // The next good record of a known or unknown type; false at the end of the data. Problems
  // met on the way are passed to the issue handler (default: collected in issues(), at most
  // kMaxStoredIssues of them; issues_reported() counts all). Records of unknown types are
  // returned too (CRC-checked; the caller skips them by type).
  bool next(RecordView& out);

  void set_issue_handler(std::function<void(const ReadIssue&)> handler) { on_issue_ = std::move(handler); }
  [[nodiscard]] const std::vector<ReadIssue>& issues() const { return issues_; }
  [[nodiscard]] std::uint64_t records_read() const { return records_read_; }
  [[nodiscard]] std::uint64_t records_skipped() const { return records_skipped_; }
  [[nodiscard]] const ReaderLimits& limits() const { return limits_; }
  // Every issue reported, also those the default handler did not keep.
  [[nodiscard]] std::uint64_t issues_reported() const { return issues_reported_; }
  // The file offset of the next byte the reader looks at.
  [[nodiscard]] std::uint64_t position() const { return buffer_offset_ + begin_; }
  static constexpr std::size_t kMaxStoredIssues = 10000;

 private:
  // (implementation state: a buffer window over the source, the file offset of its first
  // byte, counters; see recording_reader.cpp)
  bool fill(std::size_t bytes);  // ensures at least bytes are buffered from the window start
  void report(std::uint64_t offset, std::string message);
  // Skips skip bytes, then up to the next sync word; false (all consumed) at the end of the data.
  bool seek_sync(std::size_t skip);
  // The record whose sync word is at the window start: true and out set when it is good; false
  // and problem set when it is not (nothing consumed then).
  bool read_record(std::uint64_t offset, RecordView& out, std::string& problem);

  ByteSource& source_;
  ReaderLimits limits_;
  SessionHeader header_;
  std::string error_;
  bool opened_ = false;
  std::vector<std::uint8_t> buffer_;
  std::size_t begin_ = 0, end_ = 0;  // valid bytes in buffer_
  std::uint64_t buffer_offset_ = 0;  // file offset of buffer_[0]
  bool source_ended_ = false;
  std::function<void(const ReadIssue&)> on_issue_;
  std::vector<ReadIssue> issues_;
  std::uint64_t records_read_ = 0;
  std::uint64_t records_skipped_ = 0;
  std::uint64_t issues_reported_ = 0;
  bool at_boundary_ = false;  // after the header or a good record: where a record must start
};

// Payload decoders. Each checks the payload's length against its own fields (and the limits)
// and returns false with error set (naming the field) when they disagree; out is resized only
// to checked sizes (reusing out's buffers when the size is unchanged). decode_frame sets
// capture_ns = t_ns and truth_count = 0 (TRUTH records carry the truth); decode_raw_phase
// leaves out.modulation_hz alone (it is the header's camera.modulation_hz).
bool decode_frame(const RecordView& record, const ReaderLimits& limits, float depth_unit_mm, Frame& out,
                  std::string& error);
struct TruthValues {
  std::uint64_t seq = 0;
  std::uint32_t count = 0;
  std::array<float, 256> values{};  // limited by ReaderLimits::max_truth_values (<= 256)
};
bool decode_truth(const RecordView& record, const ReaderLimits& limits, TruthValues& out, std::string& error);
bool decode_raw_phase(const RecordView& record, const ReaderLimits& limits, RawPhaseFrame& out, std::string& error);
// EVENT / SIGNALS: the payload as text (checked to be a JSON object by the caller if needed).
[[nodiscard]] std::string_view payload_text(const RecordView& record);

}  // namespace respgate::recording
