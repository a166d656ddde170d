// The recorder thread (daemon/respgated/recorder_loop.hpp) against sinks that are slow, that
// fail, or that are missing, playing the processing and publisher threads here:
//   - a slow disk loses frames (counted) and never a decision; the file reads back complete,
//     in time order;
//   - a failing disk makes the recording unhealthy (audit holds), decisions wait in memory and
//     are all written, in order, once the disk takes them again;
//   - no file at all: unhealthy from the start, every decision counted as not recorded;
//   - a record the writer refuses is left out and counted, logged once, the rest is written;
//   - an exception in the recorder's loop is a counted, logged-once fault that fails the
//     recording until a retry succeeds: the thread lives on and nothing else is lost;
//   - retention deletes the oldest session files first, never the current one, and warns first.
#include <catch2/catch.hpp>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include "core/recording/recording_reader.hpp"
#include "daemon/respgated/recorder_loop.hpp"
#include "daemon/respgated/session_retention.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {

constexpr int kWidth = 64, kHeight = 48;

class TestSink final : public RecordSink {
 public:
  std::atomic<int> delay_ms{0};
  std::atomic<bool> failing{false};
  std::atomic<bool> throwing{false};  // write() throws, as nothing in a sink should
  bool write(const std::uint8_t* data, std::size_t size, std::string& error) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms.load()));
    if (throwing) throw std::runtime_error("sink exploded (test)");
    if (failing) {
      error = "No space left on device (test)";
      return false;
    }
    const std::lock_guard<std::mutex> lock(mutex_);
    bytes_.insert(bytes_.end(), data, data + size);
    return true;
  }
  bool sync(std::string&) override { return true; }
  std::vector<std::uint8_t> bytes() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return bytes_;
  }

 private:
  std::mutex mutex_;
  std::vector<std::uint8_t> bytes_;
};

RecorderOptions options(bool frames) {
  RecorderOptions o;
  o.header.camera = CameraIntrinsics::with_fov(kWidth, kHeight, 40.0);
  o.header.truth_channels = {"phase"};
  o.region_names = {"thorax", "abdomen"};
  o.frames = frames;
  o.audit_max_lag_ns = 300'000'000;
  o.retry_period_ns = 100'000'000;
  return o;
}

// Processing and publisher for one frame: a frame copy when a slot is free, then the decision.
// unwritable_frame: the copy claims a width its pixels do not have (the writer refuses it).
void produce(std::uint64_t seq, RecordDecisionRing& ring, RecordFramePool* frames, SharedState& state,
             bool unwritable_frame = false) {
  const std::int64_t t_ns = static_cast<std::int64_t>(seq) * 5'000'000;
  RecordFramePool::Index slot = 0;
  if (frames) {
    if (frames->acquire_free(slot)) {
      Frame& f = frames->frame(slot);
      f.width = unwritable_frame ? kWidth + 1 : kWidth;
      f.seq = seq;
      f.capture_ns = t_ns;
      std::fill(f.depth.begin(), f.depth.end(), static_cast<std::uint16_t>(seq));
      f.truth_count = 1;
      f.truth[0] = 0.5f;
      frames->publish_filled(slot);
    } else {
      state.frames_not_recorded.fetch_add(1);
    }
  }
  FrameResult r;
  r.seq = seq;
  r.capture_ns = t_ns;
  r.has_frame = true;
  r.region_count = 2;
  r.gating_signal = static_cast<double>(seq) * 0.25;
  REQUIRE(ring.try_push(r));  // the recorder drains the ring at once: it never fills
}

struct ReadBack {
  std::vector<std::uint64_t> signal_seqs;
  std::size_t frames = 0, truths = 0;
  bool times_monotonic = true;
  std::size_t issues = 0;
};

ReadBack read_back(const std::vector<std::uint8_t>& bytes) {
  ReadBack out;
  recording::MemoryByteSource source(bytes);
  recording::RecordingReader reader(source);
  REQUIRE(reader.open());
  recording::RecordView r;
  std::int64_t last_t = INT64_MIN;
  while (reader.next(r)) {
    const auto type = static_cast<recording::RecordType>(r.type);
    if (type == recording::RecordType::kEvent) continue;  // session start/end: recorder clock
    if (r.t_ns < last_t) out.times_monotonic = false;
    last_t = r.t_ns;
    if (type == recording::RecordType::kSignals)
      out.signal_seqs.push_back(test::parse_signal_record(recording::payload_text(r)).seq);
    if (type == recording::RecordType::kFrame) ++out.frames;
    if (type == recording::RecordType::kTruth) ++out.truths;
  }
  out.issues = reader.issues().size();
  return out;
}

bool wait_for(const std::function<bool()>& condition, int timeout_ms) {
  for (int i = 0; i < timeout_ms / 5; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return condition();
}

}  // namespace

TEST_CASE("a slow disk loses frames, counted, and never a decision") {
  SharedState state;
  auto ring = std::make_unique<RecordDecisionRing>();
  auto frames = std::make_unique<RecordFramePool>(kWidth, kHeight);
  TestSink sink;
  sink.delay_ms = 150;  // each write: far slower than the frames come
  const RecorderOptions o = options(true);
  std::jthread recorder([&](std::stop_token stop) { run_recorder(&sink, *ring, frames.get(), state, o, stop); });
  constexpr std::uint64_t kCount = 300;
  for (std::uint64_t seq = 1; seq <= kCount; ++seq) {
    produce(seq, *ring, frames.get(), state);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  recorder.request_stop();
  recorder.join();

  const ReadBack back = read_back(sink.bytes());
  CHECK(back.issues == 0);
  CHECK(back.times_monotonic);
  REQUIRE(back.signal_seqs.size() == kCount);
  for (std::uint64_t i = 0; i < kCount; ++i) CHECK(back.signal_seqs[i] == i + 1);
  CHECK(state.decisions_recorded.load() == kCount);
  CHECK(state.decisions_not_recorded.load() == 0);
  INFO(state.frames_recorded.load() << " frames recorded, " << state.frames_not_recorded.load() << " not");
  CHECK(state.frames_not_recorded.load() > 0);
  CHECK(state.frames_recorded.load() + state.frames_not_recorded.load() == kCount);
  CHECK(back.frames == state.frames_recorded.load());
  CHECK(back.truths == back.frames);
}

TEST_CASE("a failing disk: unhealthy while failing, decisions kept in memory and written in order once it recovers") {
  SharedState state;
  auto ring = std::make_unique<RecordDecisionRing>();
  TestSink sink;
  const RecorderOptions o = options(false);
  std::jthread recorder([&](std::stop_token stop) { run_recorder(&sink, *ring, nullptr, state, o, stop); });
  std::uint64_t seq = 0;
  for (; seq < 20; ++seq) produce(seq + 1, *ring, nullptr, state);
  CHECK(wait_for([&] { return state.decisions_recorded.load() == 20; }, 2000));
  CHECK(state.recording_healthy.load());

  sink.failing = true;
  for (; seq < 60; ++seq) {
    produce(seq + 1, *ring, nullptr, state);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  CHECK(wait_for([&] { return !state.recording_healthy.load(); }, 2000));
  CHECK(state.recording.load() == static_cast<int>(SharedState::Recording::kFailed));
  CHECK(state.decisions_recorded.load() == 20);

  sink.failing = false;
  CHECK(wait_for([&] { return state.recording_healthy.load() && state.decisions_recorded.load() == 60; }, 3000));
  recorder.request_stop();
  recorder.join();
  const ReadBack back = read_back(sink.bytes());
  CHECK(back.issues == 0);
  REQUIRE(back.signal_seqs.size() == 60);
  for (std::uint64_t i = 0; i < 60; ++i) CHECK(back.signal_seqs[i] == i + 1);
  CHECK(state.decisions_not_recorded.load() == 0);
}

TEST_CASE("without a session file every decision counts as not recorded and the recording is unhealthy") {
  SharedState state;
  auto ring = std::make_unique<RecordDecisionRing>();
  const RecorderOptions o = options(false);
  std::jthread recorder([&](std::stop_token stop) { run_recorder(nullptr, *ring, nullptr, state, o, stop); });
  for (std::uint64_t seq = 1; seq <= 10; ++seq) produce(seq, *ring, nullptr, state);
  CHECK(wait_for([&] { return state.decisions_not_recorded.load() == 10; }, 2000));
  CHECK_FALSE(state.recording_healthy.load());
  recorder.request_stop();
  recorder.join();
}

namespace {

// The log lines of a test, kept in memory (the default logger is restored afterwards).
class CapturedLog {
 public:
  CapturedLog() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256)), previous_(spdlog::default_logger()) {
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", sink_));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;

  [[nodiscard]] std::size_t count(const std::string& text) const {
    std::size_t n = 0;
    for (const auto& line : sink_->last_formatted())
      if (line.find(text) != std::string::npos) ++n;
    return n;
  }
  [[nodiscard]] std::string all() const {
    std::string out;
    for (const auto& line : sink_->last_formatted()) out += line;
    return out;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
  std::shared_ptr<spdlog::logger> previous_;
};

}  // namespace

TEST_CASE("a frame the writer refuses is left out and counted, logged once; every decision is written") {
  CapturedLog log;
  SharedState state;
  auto ring = std::make_unique<RecordDecisionRing>();
  auto frames = std::make_unique<RecordFramePool>(kWidth, kHeight);
  TestSink sink;
  const RecorderOptions o = options(true);
  std::jthread recorder([&](std::stop_token stop) { run_recorder(&sink, *ring, frames.get(), state, o, stop); });
  constexpr std::uint64_t kCount = 40;
  for (std::uint64_t seq = 1; seq <= kCount; ++seq) {
    produce(seq, *ring, frames.get(), state, seq % 10 == 3);  // 4 frames cannot be written
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  recorder.request_stop();
  recorder.join();

  const ReadBack back = read_back(sink.bytes());
  CHECK(back.issues == 0);
  REQUIRE(back.signal_seqs.size() == kCount);
  CHECK(state.decisions_recorded.load() == kCount);
  CHECK(state.decisions_not_recorded.load() == 0);
  CHECK(state.frames_not_recorded.load() == 4);
  CHECK(state.frames_recorded.load() == kCount - 4);
  CHECK(back.frames == kCount - 4);
  CHECK(back.truths == back.frames);  // a refused frame's truth is left out with it
  CHECK(state.recorder_faults.load() == 0);
  INFO(log.all());
  CHECK(log.count("a FRAME record cannot be written (FRAME: depth has 3072 values, width*height is 3120)") == 1);
}

TEST_CASE("an exception in the recorder loop is a counted fault: the recording fails, then recovers, nothing lost") {
  CapturedLog log;
  SharedState state;
  auto ring = std::make_unique<RecordDecisionRing>();
  TestSink sink;
  const RecorderOptions o = options(false);
  std::jthread recorder([&](std::stop_token stop) { run_recorder(&sink, *ring, nullptr, state, o, stop); });
  std::uint64_t seq = 0;
  for (; seq < 10; ++seq) produce(seq + 1, *ring, nullptr, state);
  CHECK(wait_for([&] { return state.decisions_recorded.load() == 10; }, 2000));

  sink.throwing = true;
  for (; seq < 40; ++seq) {
    produce(seq + 1, *ring, nullptr, state);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  CHECK(wait_for([&] { return state.recorder_faults.load() >= 2; }, 2000));  // retried, still throwing
  CHECK_FALSE(state.recording_healthy.load());
  CHECK(state.recording.load() == static_cast<int>(SharedState::Recording::kFailed));
  CHECK(state.decisions_recorded.load() == 10);

  sink.throwing = false;
  CHECK(wait_for([&] { return state.recording_healthy.load() && state.decisions_recorded.load() == 40; }, 3000));
  CHECK(state.recording.load() == static_cast<int>(SharedState::Recording::kOk));
  recorder.request_stop();
  recorder.join();
  const ReadBack back = read_back(sink.bytes());
  CHECK(back.issues == 0);
  REQUIRE(back.signal_seqs.size() == 40);
  for (std::uint64_t i = 0; i < 40; ++i) CHECK(back.signal_seqs[i] == i + 1);
  CHECK(state.decisions_not_recorded.load() == 0);
  INFO(log.all());
  CHECK(log.count("sink exploded (test) (in the recorder thread)") == 1);  // once, however often it threw
}

TEST_CASE("retention: the oldest session files go first until the total fits, never the current one") {
  CapturedLog log;
  const std::string dir = test::temp_path("retention");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto now = std::filesystem::file_time_type::clock::now();
  // a (oldest) .. d, 1000 bytes each; the current file c is older than d, and not a session
  // file's name is never looked at.
  for (const char* name : {"a", "b", "c", "d"}) {
    const std::string path = dir + "/" + name + ".rgrec";
    test::write_file(path, std::string(1000, 'x'));
    std::filesystem::last_write_time(path, now - std::chrono::minutes(10 * ('e' - name[0])));
  }
  test::write_file(dir + "/e.txt", std::string(5000, 'x'));

  SECTION("unlimited: nothing goes") {
    CHECK(enforce_retention(dir, 0, dir + "/c.rgrec").deleted.empty());
    CHECK(log.count("deleted") == 0);
  }
  SECTION("within the limit: nothing goes") {
    const RetentionPass pass = enforce_retention(dir, 4000, dir + "/c.rgrec");
    CHECK(pass.total_bytes == 4000);
    CHECK(pass.deleted.empty());
  }
  SECTION("over it: the oldest first, the current one skipped") {
    const RetentionPass pass = enforce_retention(dir, 1500, dir + "/c.rgrec");
    CHECK(pass.deleted == std::vector<std::string>{dir + "/a.rgrec", dir + "/b.rgrec", dir + "/d.rgrec"});
    CHECK(std::filesystem::exists(dir + "/c.rgrec"));
    CHECK(std::filesystem::exists(dir + "/e.txt"));
    CHECK(log.count("warning") >= 1);
    const std::string all = log.all();
    CHECK(all.find("more than recording.max_total_gb") < all.find("deleted the session file " + dir + "/a.rgrec"));
    CHECK(log.count("more than recording.max_total_gb") == 1);  // one warning per pass
  }
  SECTION("a limit only the current file exceeds: everything else goes, the current one stays") {
    const RetentionPass pass = enforce_retention(dir, 10, dir + "/./c.rgrec");
    CHECK(pass.deleted.size() == 3);
    CHECK(std::filesystem::exists(dir + "/c.rgrec"));
  }
}

namespace {

// A sink that writes into a TestSink the test keeps (the recorder closes its files as it rotates).
class ForwardSink final : public RecordSink {
 public:
  explicit ForwardSink(std::shared_ptr<TestSink> target) : target_(std::move(target)) {}
  bool write(const std::uint8_t* data, std::size_t size, std::string& error) override {
    return target_->write(data, size, error);
  }
  bool sync(std::string& error) override { return target_->sync(error); }

 private:
  std::shared_ptr<TestSink> target_;
};

}  // namespace

TEST_CASE("rotation: every decision and frame in exactly one file, in order, each file with its own header") {
  CapturedLog log;
  SharedState state;
  auto ring = std::make_unique<RecordDecisionRing>();
  auto frames = std::make_unique<RecordFramePool>(kWidth, kHeight);
  TestSink first;
  std::mutex files_mutex;
  std::vector<std::shared_ptr<TestSink>> later;  // index 1, 2, ...
  std::vector<int> indices;
  int opens = 0;
  RecorderOptions o = options(true);
  o.header.session_id = "room1_test";
  o.max_file_ns = 80'000'000;
  o.open_next = [&](int index, recording::SessionHeader& header, std::string& path,
                    std::string& error) -> std::unique_ptr<RecordSink> {
    const std::lock_guard<std::mutex> lock(files_mutex);
    if (++opens == 2) {  // one file that cannot be created: the current one goes on
      error = "Permission denied (test)";
      return nullptr;
    }
    header.created_utc = "2026-01-01T00:00:0" + std::to_string(index) + "Z";
    path = "file" + std::to_string(index);
    indices.push_back(index);
    later.push_back(std::make_shared<TestSink>());
    return std::make_unique<ForwardSink>(later.back());
  };
  std::jthread recorder([&](std::stop_token stop) { run_recorder(&first, *ring, frames.get(), state, o, stop); });
  constexpr std::uint64_t kCount = 200;
  for (std::uint64_t seq = 1; seq <= kCount; ++seq) {
    produce(seq, *ring, frames.get(), state);
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  recorder.request_stop();
  recorder.join();

  REQUIRE(later.size() >= 2);
  // The indices count up without a gap, whatever failed to open in between.
  for (std::size_t i = 0; i < indices.size(); ++i) CHECK(indices[i] == static_cast<int>(i) + 1);
  CHECK(log.count("cannot start the next session file (Permission denied (test))") == 1);
  std::vector<std::vector<std::uint8_t>> files{first.bytes()};
  for (const auto& sink : later) files.push_back(sink->bytes());
  std::vector<std::uint64_t> seqs;
  std::size_t frames_in_files = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    INFO("file " << i);
    recording::MemoryByteSource source(files[i]);
    recording::RecordingReader reader(source);
    REQUIRE(reader.open());
    CHECK(reader.header().session_id == "room1_test");
    CHECK(reader.header().file_index == static_cast<int>(i));
    const ReadBack back = read_back(files[i]);
    CHECK(back.issues == 0);
    CHECK(back.truths == back.frames);
    seqs.insert(seqs.end(), back.signal_seqs.begin(), back.signal_seqs.end());
    frames_in_files += back.frames;
  }
  REQUIRE(seqs.size() == kCount);
  for (std::uint64_t i = 0; i < kCount; ++i) REQUIRE(seqs[i] == i + 1);
  CHECK(frames_in_files == state.frames_recorded.load());
  CHECK(state.frames_recorded.load() + state.frames_not_recorded.load() == kCount);
  CHECK(state.decisions_recorded.load() == kCount);
  // DaemonStatus names the file being written.
  const std::shared_ptr<const std::string> current = state.recording_file.load();
  REQUIRE(current);
  CHECK(*current == "file" + std::to_string(indices.back()));
}
