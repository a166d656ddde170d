#include "daemon/respgated/recorder_loop.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <deque>
#include <filesystem>
#include <typeinfo>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "core/recording/recording_writer.hpp"
#include "daemon/respgated/command_record.hpp"
#include "daemon/respgated/realtime.hpp"
#include "daemon/respgated/session_retention.hpp"
#include "daemon/respgated/signals_record.hpp"
#include "drivers/clock.hpp"

namespace respgate {

namespace {

// A session file. A write that fails is undone (the file is cut back to its last whole
// write), so a retry appends after whole records only.
class FileSink final : public RecordSink {
 public:
  explicit FileSink(int fd) : fd_(fd) {}
  ~FileSink() override { ::close(fd_); }
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;

  bool write(const std::uint8_t* data, std::size_t size, std::string& error) override {
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd_, data + done, size - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      error = n == 0 ? std::string("no progress") : std::strerror(errno);
      static_cast<void>(::ftruncate(fd_, static_cast<off_t>(size_)));
      static_cast<void>(::lseek(fd_, static_cast<off_t>(size_), SEEK_SET));
      return false;
    }
    size_ += size;
    return true;
  }
  bool sync(std::string& error) override {
    if (::fdatasync(fd_) == 0) return true;
    error = std::strerror(errno);
    return false;
  }

 private:
  int fd_;
  std::uint64_t size_ = 0;
};

}  // namespace

std::unique_ptr<RecordSink> open_session_file(const std::string& directory, const std::string& file_stem,
                                              std::string& path, std::string& error) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) {
    error = "cannot create the recording directory \"" + directory + "\": " + ec.message();
    return nullptr;
  }
  for (int attempt = 0; attempt < 100; ++attempt) {
    path = directory + "/" + file_stem;
    // Appended, not "-" + std::to_string(attempt): GCC 12 at -O3 inlines operator+(const char*,
    // string&&) into a memcpy it wrongly believes may overlap (a known false -Wrestrict).
    if (attempt != 0) {
      path += '-';
      path += std::to_string(attempt);
    }
    path += ".rgrec";
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
    if (fd >= 0) return std::make_unique<FileSink>(fd);
    if (errno != EEXIST) {
      error = "cannot create the session file \"" + path + "\": " + std::strerror(errno);
      return nullptr;
    }
  }
  error = "cannot create a new session file in \"" + directory + "\": 100 names taken";
  return nullptr;
}

namespace {

constexpr std::int64_t kIdleWait_ns = 20'000'000;  // with nothing to write: the periodic work's pace

class Recorder {
 public:
  Recorder(RecordSink* sink, RecordDecisionRing& ring, RecordFramePool* frames, SharedState& state,
           const RecorderOptions& options)
      : sink_(sink),
        ring_(ring),
        frames_(frames),
        state_(state),
        options_(options),
        header_(options.header),
        current_path_(options.current_path) {
    buffer_.reserve(2u << 20);
    // The header is encoded once per file: a header the writer refuses leaves the session without a file.
    std::string error;
    if (sink_ && !recording::append_file_header(header_bytes_, header_, error)) {
      spdlog::error("recording: the session header cannot be written ({}); nothing is recorded", error);
      sink_ = nullptr;
    }
    state_.recording = static_cast<int>(sink_ ? SharedState::Recording::kOk : SharedState::Recording::kFailed);
    state_.recording_healthy = sink_ != nullptr;
  }

  // Moves everything waiting on the rings into memory of our own.
  void drain(std::int64_t now) {
    FrameResult r;
    bool took = false;
    while (ring_.try_pop(r)) {
      took = true;
      if (decisions_.size() >= options_.max_pending_decisions) {
        lose_decisions(1, now);
        continue;
      }
      decisions_.push_back({r, now});
    }
    if (took) state_.publisher_wakeup.notify();  // a replay's publisher may wait for room
    RecordFramePool::Index slot = 0;
    while (frames_ && frames_->take_filled(slot)) frame_slots_.push_back({slot, now});
    // After the decisions: a command applied before frame S is on its ring before S's decision
    // was published, so every command due before a decision taken above is here now.
    CommandRecord c;
    while (options_.processing_commands && options_.processing_commands->try_pop(c))
      (c.has_before_seq ? seq_commands_ : other_commands_).push_back({c, now});
    while (options_.refused_commands && options_.refused_commands->try_pop(c)) other_commands_.push_back({c, now});
  }

  // Writes what is waiting, a batch at a time, until nothing is left or a write fails.
  void flush(std::int64_t now, bool final_flush) {
    if (!sink_) {
      lose_decisions(decisions_.size(), now);
      decisions_.clear();
      seq_commands_.clear();
      other_commands_.clear();
      while (!frame_slots_.empty()) drop_front_frame();
      return;
    }
    if (backing_off(now)) {
      // Frames must not wait for a disk that fails: processing needs the slots back.
      while (!frame_slots_.empty()) drop_front_frame();
      return;
    }
    while (true) {
      if (rotation_due(now)) start_next_file(now);
      if (!compose_batch(now, final_flush)) break;
      std::string error;
      // A batch of refused records only has nothing to write, but is done with all the same.
      if (buffer_.empty()) {
        commit_batch(now);
      } else if (sink_->write(buffer_.data(), buffer_.size(), error)) {
        if (failed_)
          spdlog::warn("recording: writing to the session file again ({} decisions waited in memory)",
                       decisions_.size());
        failed_ = false;
        header_written_ = true;
        state_.recording_bytes.fetch_add(buffer_.size(), std::memory_order_relaxed);
        commit_batch(now);
      } else {
        if (!failed_)
          spdlog::error("recording: write failed ({}); decisions wait in memory, retried every {} ms", error,
                        options_.retry_period_ns / 1'000'000);
        fail_until_retry(now);
        drop_batch();
        break;
      }
    }
    if (!failed_ && now - last_sync_ns_ >= options_.sync_period_ns) {
      std::string error;
      if (!sink_->sync(error)) spdlog::warn("recording: fdatasync failed: {}", error);
      last_sync_ns_ = now;
    }
  }

  // Retention at start and then every retention period (the current file grows meanwhile).
  void keep_retention(std::int64_t now) {
    if (options_.max_total_bytes == 0 ||
        (last_retention_ns_ != 0 && now - last_retention_ns_ < options_.retention_period_ns))
      return;
    last_retention_ns_ = now;
    const RetentionPass pass = enforce_retention(options_.directory, options_.max_total_bytes, current_path_);
    warn_near_retention_limit(pass);
  }

  // A warning once the session files pass 90 % of recording.max_total_gb, before retention has
  // to delete anything (again after they fell below it): time for someone to archive them.
  void warn_near_retention_limit(const RetentionPass& pass) {
    const bool near = static_cast<double>(pass.total_bytes) > 0.9 * static_cast<double>(options_.max_total_bytes);
    if (near && !near_retention_limit_ && pass.deleted.empty())
      spdlog::warn(
          "recording: the session files in {} take {} bytes, over 90 % of recording.max_total_gb ({} bytes): the "
          "oldest will be deleted once they exceed it; archive them now to keep them",
          options_.directory, pass.total_bytes, options_.max_total_bytes);
    near_retention_limit_ = near;
  }

  void update_health(std::int64_t now) {
    const bool lagging = !decisions_.empty() && now - decisions_.front().arrival_ns > options_.audit_max_lag_ns;
    const bool lost_recently = last_loss_ns_ != 0 && now - last_loss_ns_ <= options_.audit_max_lag_ns;
    const bool healthy = sink_ && !failed_ && !lagging && !lost_recently;
    if (!healthy && state_.recording_healthy.load() && sink_)
      spdlog::warn("recording: decisions are not reaching the session file ({})", failed_   ? "write failed"
                                                                                  : lagging ? "the disk is too slow"
                                                                                            : "decisions were lost");
    state_.recording_healthy.store(healthy);
    state_.recording.store(
        static_cast<int>(sink_ && !failed_ ? SharedState::Recording::kOk : SharedState::Recording::kFailed));
    const std::uint64_t lost_frames = state_.frames_not_recorded.load(std::memory_order_relaxed);
    if (lost_frames != reported_lost_frames_ && now - last_frame_warning_ns_ > 10'000'000'000) {
      spdlog::warn("recording: {} frames could not be recorded so far (disk too slow or failing)", lost_frames);
      reported_lost_frames_ = lost_frames;
      last_frame_warning_ns_ = now;
    }
  }

  // An exception out of the loop's body: counted, logged the first time for its kind, and
  // handled as a failed write (the recording is failed until a retry succeeds). The batch
  // being composed is dropped: its frames are lost (counted), its decisions and commands are
  // still queued and go into the next batch.
  void fault(const std::exception& e, std::int64_t now) {
    state_.recorder_faults.fetch_add(1, std::memory_order_relaxed);
    const std::string kind = typeid(e).name();
    if (std::find(logged_fault_kinds_.begin(), logged_fault_kinds_.end(), kind) == logged_fault_kinds_.end()) {
      logged_fault_kinds_.push_back(kind);
      spdlog::error(
          "recording: {} (in the recorder thread); the recording is failed until a retry in {} ms succeeds, gating "
          "goes on; faults of this kind are counted (recorder_faults), not logged again",
          e.what(), options_.retry_period_ns / 1'000'000);
    }
    drop_batch();
    fail_until_retry(now);
    state_.recording_healthy.store(false);
    state_.recording.store(static_cast<int>(SharedState::Recording::kFailed));
  }

  // The last record: what the session's counters say, for whoever reads the file later.
  void finish(std::int64_t now) {
    if (!sink_ || failed_ || !header_written_) return;
    nlohmann::ordered_json end;
    end["kind"] = "session_end";
    end["frames_received"] = state_.frames_received.load();
    end["frames_dropped"] = state_.frames_dropped.load();
    end["frames_processed"] = state_.frames_processed.load();
    end["decisions_published"] = state_.decisions_published.load();
    end["decisions_recorded"] = state_.decisions_recorded.load();
    end["decisions_not_recorded"] = state_.decisions_not_recorded.load();
    end["frames_recorded"] = state_.frames_recorded.load();
    end["frames_not_recorded"] = state_.frames_not_recorded.load();
    end["commands_received"] = state_.commands_received.load();
    end["commands_accepted"] = state_.commands_accepted.load();
    end["commands_refused"] = state_.commands_refused.load();
    end["commands_rate_limited"] = state_.commands_rate_limited.load();
    end["command_records_lost"] = state_.command_records_lost.load();
    end["recorder_faults"] = state_.recorder_faults.load();
    buffer_.clear();
    if (!add_record(recording::RecordType::kEvent,
                    [&](std::string& error) { return recording::append_event(buffer_, now, dump(end), error); }))
      return;
    std::string error;
    if (sink_->write(buffer_.data(), buffer_.size(), error)) state_.recording_bytes.fetch_add(buffer_.size());
  }

  [[nodiscard]] bool idle() const { return !busy() && seq_commands_.empty(); }
  // Something to write now (a command due before a frame whose decision has not come yet is not).
  [[nodiscard]] bool busy() const { return !decisions_.empty() || !frame_slots_.empty() || !other_commands_.empty(); }
  // After a failed write or a fault, until the retry is due: nothing can be written now.
  [[nodiscard]] bool backing_off(std::int64_t now) const { return failed_ && now < next_retry_ns_; }
  [[nodiscard]] std::size_t waiting() const { return decisions_.size(); }
  [[nodiscard]] RecordSink* sink() const { return sink_; }

 private:
  struct PendingDecision {
    FrameResult result;
    std::int64_t arrival_ns;
  };
  struct PendingCommand {
    CommandRecord record;
    std::int64_t arrival_ns;
  };
  struct PendingFrame {
    RecordFramePool::Index slot;
    std::int64_t arrival_ns;
  };

  static std::string dump(const nlohmann::ordered_json& json) {
    return json.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  }

  void lose_decisions(std::size_t n, std::int64_t now) {
    if (n == 0) return;
    state_.decisions_not_recorded.fetch_add(n, std::memory_order_relaxed);
    last_loss_ns_ = now;
  }
  void drop_front_frame() {
    frames_->release(frame_slots_.front().slot);
    frame_slots_.pop_front();
    state_.frames_not_recorded.fetch_add(1, std::memory_order_relaxed);
  }
  void fail_until_retry(std::int64_t now) {
    failed_ = true;
    next_retry_ns_ = now + options_.retry_period_ns;
  }

  // One record into the batch by append (a writer call that sets its error text). A record the
  // writer refuses, or whose making throws (its JSON, the buffer), is left out and the batch
  // goes on without it; the first refusal of each record type is logged. The caller counts it.
  template <class Append>
  bool add_record(recording::RecordType type, Append&& append) {
    std::string error;
    try {
      if (append(error)) return true;
    } catch (const std::exception& e) {
      error = e.what();
    }
    const auto type_index = static_cast<std::size_t>(type);
    if (type_index < refusal_logged_.size() && !refusal_logged_[type_index]) {
      refusal_logged_[type_index] = true;
      spdlog::error(
          "recording: a {} record cannot be written ({}); it is left out and counted as not recorded, as is every "
          "later one of its type (not logged again)",
          recording::record_type_name(static_cast<std::uint16_t>(type)), error);
    }
    return false;
  }

  void reset_batch() {
    batch_decisions_ = batch_frames_ = batch_seq_commands_ = batch_other_commands_ = 0;
    batch_refused_decisions_ = batch_refused_commands_ = 0;
    batch_done_any_ = false;
  }

  // The batch is in the file (or had nothing to write): its decisions and commands leave the
  // queues, those the writer refused counted as not recorded.
  void commit_batch(std::int64_t now) {
    state_.decisions_recorded.fetch_add(batch_decisions_ - batch_refused_decisions_, std::memory_order_relaxed);
    lose_decisions(batch_refused_decisions_, now);
    state_.frames_recorded.fetch_add(batch_frames_, std::memory_order_relaxed);
    state_.command_records_lost.fetch_add(batch_refused_commands_, std::memory_order_relaxed);
    decisions_.erase(decisions_.begin(), decisions_.begin() + static_cast<std::ptrdiff_t>(batch_decisions_));
    seq_commands_.erase(seq_commands_.begin(),
                        seq_commands_.begin() + static_cast<std::ptrdiff_t>(batch_seq_commands_));
    other_commands_.erase(other_commands_.begin(),
                          other_commands_.begin() + static_cast<std::ptrdiff_t>(batch_other_commands_));
    buffer_.clear();
    reset_batch();
  }

  // The batch did not reach the file: its frames are lost (their slots are back with
  // processing); its decisions and commands stay queued for the next one.
  void drop_batch() {
    state_.frames_not_recorded.fetch_add(batch_frames_, std::memory_order_relaxed);
    buffer_.clear();
    reset_batch();
  }

  // A new file once the current one, with something in it, is max_file_ns old; a file that
  // cannot be opened is logged and tried again after the retry period, the current one goes on.
  [[nodiscard]] bool rotation_due(std::int64_t now) const {
    return options_.max_file_ns > 0 && options_.open_next && header_written_ && !failed_ &&
           now - file_started_ns_ >= options_.max_file_ns;
  }
  void start_next_file(std::int64_t now) {
    recording::SessionHeader next = header_;
    next.file_index = header_.file_index + 1;
    std::string path, error;
    std::unique_ptr<RecordSink> sink = options_.open_next(next.file_index, next, path, error);
    recording::Bytes next_header;
    if (sink && !recording::append_file_header(next_header, next, error)) sink.reset();
    if (!sink) {
      spdlog::error("recording: cannot start the next session file ({}); the current one goes on, retried in {} ms",
                    error, options_.retry_period_ns / 1'000'000);
      file_started_ns_ += options_.retry_period_ns;
      return;
    }
    if (std::string sync_error; !sink_->sync(sync_error)) spdlog::warn("recording: fdatasync failed: {}", sync_error);
    spdlog::info("recording: continued in {} (file {} of the session; {} was {} min long)", path, next.file_index,
                 current_path_, static_cast<double>(now - file_started_ns_) / 60e9);
    owned_sink_ = std::move(sink);  // the previous file is closed here
    sink_ = owned_sink_.get();
    header_ = std::move(next);
    header_bytes_ = std::move(next_header);
    current_path_ = path;
    state_.recording_file.store(std::make_shared<const std::string>(path));
    header_written_ = false;  // the next batch begins with the header and session_start
    file_started_ns_ = now;
    last_retention_ns_ = 0;  // the new file is the one to keep: retention runs now
    keep_retention(now);
  }

  // The file's header and the session_start EVENT, before the first batch.
  void append_session_start() {
    buffer_.insert(buffer_.end(), header_bytes_.begin(), header_bytes_.end());
    nlohmann::ordered_json start;
    start["kind"] = "session_start";
    start["region_names"] = options_.region_names;
    start["frames_recorded"] = options_.frames;
    // Replays start as the session (or this file of it) did.
    start["armed"] = header_.file_index == 0 ? options_.armed_at_start : state_.armed.load();
    add_record(recording::RecordType::kEvent, [&](std::string& error) {
      return recording::append_event(buffer_, monotonic_ns(), dump(start), error);
    });
  }

  // The front frame copy, with its truth, into the batch (or neither: a refused frame is not
  // recorded), and its slot back to processing.
  void append_front_frame() {
    const Frame& f = frames_->frame(frame_slots_.front().slot);
    const std::size_t before = buffer_.size();
    const bool written = add_record(recording::RecordType::kFrame,
                                    [&](std::string& error) { return recording::append_frame(buffer_, f, error); }) &&
                         (f.truth_count <= 0 || add_record(recording::RecordType::kTruth, [&](std::string& error) {
                            return recording::append_truth(buffer_, f, error);
                          }));
    frames_->release(frame_slots_.front().slot);
    frame_slots_.pop_front();
    batch_done_any_ = true;
    if (written) {
      ++batch_frames_;
    } else {
      buffer_.resize(before);  // a frame is recorded with its truth or not at all
      state_.frames_not_recorded.fetch_add(1, std::memory_order_relaxed);
    }
  }

  void append_decision(const FrameResult& r) {
    batch_done_any_ = true;
    if (!add_record(recording::RecordType::kSignals, [&](std::string& error) {
          return recording::append_signals(buffer_, r.capture_ns, signals_record_json(r, options_.region_names), error);
        }))
      ++batch_refused_decisions_;
  }

  void append_command(const CommandRecord& c, std::int64_t t_ns) {
    batch_done_any_ = true;
    if (!add_record(recording::RecordType::kEvent, [&](std::string& error) {
          return recording::append_event(buffer_, t_ns, command_record_json(c, options_.region_names, options_.limits),
                                         error);
        }))
      ++batch_refused_commands_;
  }

  // Up to about 1 MB of records in time order: each frame before the decision made on it.
  // Frames are copied out and their slots released; decisions stay queued until written.
  // False when there is nothing to do.
  bool compose_batch(std::int64_t now, bool final_flush) {
    buffer_.clear();
    reset_batch();
    if (!header_written_) append_session_start();
    constexpr std::size_t kBatchBytes = 1u << 20;
    std::size_t next_decision = 0;
    while (buffer_.size() < kBatchBytes) {
      const bool have_decision = next_decision < decisions_.size();
      if (!frame_slots_.empty()) {
        const Frame& f = frames_->frame(frame_slots_.front().slot);
        const bool due = have_decision ? f.seq <= decisions_[next_decision].result.seq
                                       : final_flush || now - frame_slots_.front().arrival_ns > options_.frame_wait_ns;
        if (due) {
          append_front_frame();
          continue;
        }
      }
      if (!have_decision) break;
      const FrameResult& r = decisions_[next_decision].result;
      // The commands before it: applied before this frame, or refused before it arrived.
      while (batch_seq_commands_ < seq_commands_.size() &&
             seq_commands_[batch_seq_commands_].record.before_seq <= r.seq)
        append_command(seq_commands_[batch_seq_commands_++].record, r.capture_ns);
      while (batch_other_commands_ < other_commands_.size() &&
             other_commands_[batch_other_commands_].arrival_ns <= decisions_[next_decision].arrival_ns)
        append_command(other_commands_[batch_other_commands_++].record, r.capture_ns);
      append_decision(r);
      ++next_decision;
    }
    batch_decisions_ = next_decision;
    if (next_decision == decisions_.size()) {  // nothing left to wait for (commands due before a later frame do)
      for (; batch_other_commands_ < other_commands_.size(); ++batch_other_commands_) {
        const CommandRecord& c = other_commands_[batch_other_commands_].record;
        append_command(c, c.t_ns);
      }
      for (; final_flush && batch_seq_commands_ < seq_commands_.size(); ++batch_seq_commands_) {
        const CommandRecord& c = seq_commands_[batch_seq_commands_].record;
        append_command(c, c.t_ns);
      }
    }
    return !buffer_.empty() || batch_done_any_;
  }

  RecordSink* sink_;
  RecordDecisionRing& ring_;
  RecordFramePool* frames_;
  SharedState& state_;
  const RecorderOptions& options_;
  recording::SessionHeader header_;  // of the current file
  std::string current_path_;
  std::unique_ptr<RecordSink> owned_sink_;  // every file after the first
  std::int64_t file_started_ns_ = monotonic_ns();
  std::int64_t last_retention_ns_ = 0;
  bool near_retention_limit_ = false;
  recording::Bytes header_bytes_;
  std::deque<PendingDecision> decisions_;
  std::deque<PendingFrame> frame_slots_;
  std::deque<PendingCommand> seq_commands_, other_commands_;
  recording::Bytes buffer_;
  std::size_t batch_decisions_ = 0, batch_frames_ = 0, batch_seq_commands_ = 0, batch_other_commands_ = 0;
  std::size_t batch_refused_decisions_ = 0, batch_refused_commands_ = 0;
  bool batch_done_any_ = false;           // a record was taken from a queue (written or refused)
  std::array<bool, 8> refusal_logged_{};  // by record type
  std::vector<std::string> logged_fault_kinds_;
  bool header_written_ = false;
  bool failed_ = false;
  std::int64_t next_retry_ns_ = 0;
  std::int64_t last_sync_ns_ = 0;
  std::int64_t last_loss_ns_ = 0;
  std::uint64_t reported_lost_frames_ = 0;
  std::int64_t last_frame_warning_ns_ = 0;
};

}  // namespace

void run_recorder(RecordSink* sink, RecordDecisionRing& decisions, RecordFramePool* frames, SharedState& state,
                  const RecorderOptions& options, std::stop_token stop) {
  name_this_thread("rg-record");
  Recorder recorder(sink, decisions, frames, state, options);
  std::stop_callback wake_on_stop(stop, [&] { state.recorder_wakeup.notify(); });
  while (!stop.stop_requested()) {
    const std::uint32_t seen = state.recorder_wakeup.epoch();
    const std::int64_t now = monotonic_ns();
    state.recorder.beat(now);  // supervision.hpp
    try {
      recorder.drain(now);
      recorder.flush(now, false);
      recorder.keep_retention(now);
      recorder.update_health(now);
    } catch (const std::exception& e) {
      recorder.fault(e, now);
    }
    // Woken by each decision or frame copy; bounded for the periodic sync, retries and the
    // audit lag check. While a retry is not due, decisions are only moved into memory.
    if (!recorder.busy() || recorder.backing_off(now)) state.recorder_wakeup.wait_for(seen, kIdleWait_ns);
  }
  // Everything left (the publisher's last decisions are in by now); a failing disk gets a few
  // retries, bounded.
  const std::int64_t give_up_ns = monotonic_ns() + 3'000'000'000;
  while (true) {
    const std::int64_t now = monotonic_ns();
    try {
      recorder.drain(now);
      recorder.flush(now, true);
    } catch (const std::exception& e) {
      recorder.fault(e, now);
    }
    if (recorder.idle() || now > give_up_ns) break;
    sleep_for_ns(50'000'000);
  }
  if (!recorder.idle())
    spdlog::error("recording: {} decisions could not be written before stopping", recorder.waiting());
  try {
    recorder.finish(monotonic_ns());
  } catch (const std::exception& e) {
    recorder.fault(e, monotonic_ns());
  }
  if (RecordSink* last = recorder.sink()) {
    std::string error;
    if (!last->sync(error)) spdlog::warn("recording: fdatasync failed: {}", error);
  }
}

}  // namespace respgate
