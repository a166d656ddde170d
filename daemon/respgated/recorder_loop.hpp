#pragma once
// The recorder loop: writes the session file (core/recording/) off the real-time path.
// Every published decision arrives on a ring from the publisher and is moved at once into memory of the recorder's own,
// so a slow or full disk never fills the ring and never slows the gate: decisions wait in memory (up to
// max_pending_decisions, about an hour) until the disk takes them. Frames (when recorded) arrive as copies in a small
// pool; when the disk is slow the pool runs full and processing counts the frames it could not hand over
// (frames_not_recorded), it never waits.
//
// A write that fails (disk full, I/O error) is reported once and retried every second; the
// file stays readable up to its last whole record (the reader resynchronises after a partial
// one). A record the writer refuses (a frame of a size the reader would refuse, say) is left
// out and counted as not recorded, logged the first time for its record type. An exception
// in the loop's body (std::exception) is counted (recorder_faults), logged once per kind and
// handled as a failed write: the thread goes on, gating is never stopped by it.
// recording_healthy goes false while decisions are not reaching the file: a write failed or
// threw, decisions were lost, or the oldest decision waiting is older than audit_max_lag.
// With recording.audit_required, processing then holds the beam (recording_failed).
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "core/recording/recording_format.hpp"
#include "daemon/respgated/command_loop.hpp"
#include "daemon/respgated/shared_state.hpp"

namespace respgate {

// Where the bytes go. The file sink in production; tests give slow or failing ones.
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  // All of the bytes, or false with error set (nothing is known about a partial write).
  virtual bool write(const std::uint8_t* data, std::size_t size, std::string& error) = 0;
  virtual bool sync(std::string& error) = 0;  // to stable storage
};

// Creates the directory (mode 0750) if needed and a new file in it, never overwriting one.
// Returns null with error set when that fails.
std::unique_ptr<RecordSink> open_session_file(const std::string& directory, const std::string& file_stem,
                                              std::string& path, std::string& error);

struct RecorderOptions {
  recording::SessionHeader header;
  std::vector<std::string> region_names;  // of the session's regions, in order
  bool frames = false;
  std::int64_t audit_max_lag_ns = 1'000'000'000;
  std::size_t max_pending_decisions = 72'000;  // an hour at 20 Hz
  std::int64_t sync_period_ns = 1'000'000'000;
  std::int64_t retry_period_ns = 1'000'000'000;
  std::int64_t frame_wait_ns = 1'000'000'000;  // a frame whose decision does not come is written anyway
  // Operator commands: applied or refused by processing (each written before the decision of
  // the frame it preceded), and refused by the command thread (written in arrival order);
  // null: none. The limits make the reasons' text; armed_at_start goes into session_start.
  CommandRecordRing* processing_commands = nullptr;
  CommandRecordRing* refused_commands = nullptr;
  WindowLimits limits;
  bool armed_at_start = false;
  // Rotation (recording.max_file_minutes): once the current file is this old (monotonic), the
  // next batch starts a new file, with a full header (header.file_index counting up) and a
  // session_start, so that each file reads and replays on its own; 0: never. open_next opens
  // file number index of the session and may set the header's created_utc; null: no rotation.
  std::int64_t max_file_ns = 0;
  std::function<std::unique_ptr<RecordSink>(int index, recording::SessionHeader& header, std::string& path,
                                            std::string& error)>
      open_next;
  // Retention (recording.max_total_gb, session_retention.hpp): at start, at every new file and
  // every retention_period_ns, the oldest session files in directory go while they take more
  // than max_total_bytes (0: unlimited); never current_path, the file being written.
  std::uint64_t max_total_bytes = 0;
  std::string directory, current_path;
  std::int64_t retention_period_ns = 10'000'000'000;
};

// Runs until stop is requested (after the publisher has stopped: its last decisions are
// recorded too; the publisher and processing wake it for each decision and frame copy), then writes what is left (a
// bounded time) and a session_end EVENT (into the last file), and returns. sink null: the file could not be opened;
// every decision counts as not recorded.
void run_recorder(RecordSink* sink, RecordDecisionRing& decisions, RecordFramePool* frames, SharedState& state,
                  const RecorderOptions& options, std::stop_token stop);

}  // namespace respgate
