// respgated's session recording, end to end:
//   - a session with frames: the file holds every published decision (SIGNALS), the frames
//     and their truth, a session_start and a session_end whose counters add up; it reads back
//     without a single issue, and replays offline;
//   - a disk that fills up mid-session (RLIMIT_FSIZE through prlimit: writes fail with EFBIG):
//     with recording.audit_required every decision after that holds with recording_failed;
//     without it the gate goes on (no recording_failed) and the log says what failed;
//     in both, the file stays readable up to its last whole record;
//   - rotation (recording.max_file_minutes): a replayed session recorded into several files,
//     every decision in exactly one of them, in order, each file with a full header and
//     replaying on its own;
//   - retention (recording.max_total_gb): the oldest session files deleted first, the current
//     one kept, a warning logged before the first deletion; a warning over 90 % of the limit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {

std::string config(bool frames, bool audit) {
  return std::string("[daemon]\nrealtime = false\n[recording]\nframes = ") + (frames ? "true" : "false") +
         "\naudit_required = " + (audit ? "true" : "false") + "\naudit_max_lag_ms = 500\n";
}

struct DecisionLog {
  std::vector<respgate_v1_GatingDecision> all;
};

// Runs respgated (prefixed by a launcher such as prlimit) for duration_s, collecting decisions.
int run_daemon(const std::string& name, const std::vector<std::string>& launcher, const std::string& config_text,
               const std::string& record_dir, double duration_s, DecisionLog& log, std::string& daemon_log) {
  const int domain = 100 + static_cast<int>(getpid() % 100);
  ipc::Participant participant(ipc::Partition::room("room1"), static_cast<dds_domainid_t>(domain));
  const auto qos = ipc::qos::decision_reader(std::chrono::milliseconds(50));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());
  const std::string config_path = test::temp_path(name + ".toml");
  test::write_file(config_path, config_text);
  std::filesystem::remove_all(record_dir);
  std::vector<std::string> argv = launcher;
  for (const std::string& a :
       {test::respgated_path(), std::string("--config"), config_path, std::string("--arm-at-start"),
        std::string("--record-dir"), record_dir, std::string("--duration"), std::to_string(duration_s)})
    argv.push_back(a);
  test::ChildProcess daemon(argv, {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path(name + ".log"));
  REQUIRE(daemon.started());
  const std::int64_t start = test::now_ns();
  int exit_code = -2;
  while (test::now_ns() - start < static_cast<std::int64_t>((duration_s + 20) * 1e9)) {
    decisions.take_each(std::chrono::milliseconds(20),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) { log.all.push_back(d); });
    int status = 0;
    if (waitpid(daemon.pid(), &status, WNOHANG) == daemon.pid()) {
      exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
  }
  daemon_log = daemon.log();
  return exit_code;
}

}  // namespace

TEST_CASE("respgated records every decision, the frames and their truth, and the file replays") {
  const std::string dir = test::temp_path("rec-full");
  DecisionLog decisions;
  std::string log;
  const int exit_code = run_daemon("rec-full", {}, config(true, false), dir, 5.0, decisions, log);
  INFO(log);
  REQUIRE(exit_code == 0);
  const auto files = test::files_in(dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents s = test::read_session(files[0]);
  REQUIRE(s.opened);
  CHECK(s.issues.empty());
  CHECK(s.header.room_id == "room1");
  CHECK(s.header.camera.width == 200);
  CHECK(s.header.truth_channels.size() == 5);
  REQUIRE(s.events.size() == 2);
  CHECK(s.events.front().kind == "session_start");
  const auto& end = s.events.back();
  CHECK(end.kind == "session_end");
  // Counters add up: every decision published is in the file, every frame received was
  // processed, and every frame is recorded with its truth.
  CHECK(end.counter("decisions_recorded") == s.signals.size());
  CHECK(end.counter("decisions_published") == s.signals.size());
  CHECK(end.counter("decisions_not_recorded") == 0);
  // (a frame or two can arrive while the daemon stops: received but never processed)
  CHECK(end.counter("frames_received") >= end.counter("frames_processed"));
  CHECK(end.counter("frames_received") <= end.counter("frames_processed") + 2);
  CHECK(end.counter("frames_recorded") == s.frames);
  CHECK(end.counter("frames_recorded") + end.counter("frames_not_recorded") == end.counter("frames_processed"));
  CHECK(s.frames > 60);
  CHECK(s.truths == s.frames);
  // The last decision recorded is the shutdown hold.
  CHECK((s.signals.back().hold_reasons & kHoldShuttingDown) != 0);

  const std::string csv = test::temp_path("rec-full.csv");
  REQUIRE(test::run(test::respgatectl_path() + " replay " + files[0] + " --csv " + csv + " 2>/dev/null") == 0);
  CHECK(test::read_csv(csv).rows.size() == s.frames);
}

TEST_CASE("a disk that fills up mid-session holds the beam in audit mode, and only warns without it") {
  for (const bool audit : {true, false}) {
    DYNAMIC_SECTION((audit ? "audit required" : "audit not required")) {
      const std::string name = audit ? "rec-audit" : "rec-noaudit";
      const std::string dir = test::temp_path(name);
      DecisionLog decisions;
      std::string log;
      // 1 MB: six frames, about a third of a second of recording with frames.
      const int exit_code = run_daemon(name, {"/usr/bin/prlimit", "--fsize=1000000", "--"}, config(true, audit), dir,
                                       5.0, decisions, log);
      INFO(log);
      REQUIRE(exit_code == 0);  // EFBIG is an error the recorder survives; SIGXFSZ is ignored
      CHECK(log.find("recording: write failed") != std::string::npos);
      REQUIRE(decisions.all.size() > 20);
      std::size_t held_for_recording = 0, later = 0;
      for (const auto& d : decisions.all) {
        if (d.frame_seq < 40) continue;                    // the first two seconds: the disk may not have filled yet
        if (d.hold_reasons & kHoldShuttingDown) continue;  // the publisher's own last word
        ++later;
        if (d.hold_reasons & kHoldRecordingFailed) {
          ++held_for_recording;
          CHECK_FALSE(d.beam_enable);
        }
      }
      INFO(held_for_recording << " of " << later
                              << " decisions after the first two seconds held with recording_failed");
      if (audit) {
        // Nearly all: between failures, a short signals-only write can still fit in what is
        // left of the limit, and while it does, decisions are being recorded.
        CHECK(held_for_recording >= later * 9 / 10);
      } else {
        CHECK(held_for_recording == 0);
      }
      // What was written is readable to its last whole record.
      const auto files = test::files_in(dir, ".rgrec");
      REQUIRE(files.size() == 1);
      const test::SessionContents s = test::read_session(files[0]);
      REQUIRE(s.opened);
      CHECK(s.issues.empty());
      CHECK(s.frames > 0);
    }
  }
}

namespace {

// respgated replaying a phantom session at the recorded pace (no frame is ever dropped: the
// replay waits for a free slot) into record_dir with extra configuration; the daemon's log.
std::string record_replay(const std::string& name, double seconds, const std::string& extra_config,
                          const std::string& record_dir) {
  const std::string session = test::temp_path(name + "-source.rgrec");
  REQUIRE(test::make_sim_session(session, seconds, 96, 96));
  const std::string config_path = test::temp_path(name + ".toml");
  test::write_file(config_path, "[daemon]\nrealtime = false\n" + extra_config);
  const std::string log = test::temp_path(name + ".log");
  const int domain = 100 + static_cast<int>(getpid() % 100);
  const int status =
      test::run("RESPGATE_DDS_DOMAIN=" + std::to_string(domain) + " " + test::respgated_path() + " -c " + config_path +
                " --replay " + session + " --arm-at-start --skip-duplicate-check --record-dir " + record_dir + " >" +
                log + " 2>&1");
  const std::string text = test::read_file(log);
  INFO(text);
  REQUIRE(status == 0);
  return text;
}

}  // namespace

TEST_CASE("rotation: a session in several files loses and repeats no record, and each file stands alone") {
  const std::string dir = test::temp_path("rec-rotate");
  std::filesystem::remove_all(dir);
  // 5 s of frames, a new file every 0.9 s.
  const std::string log =
      record_replay("rec-rotate", 5.0, "[recording]\nframes = true\nmax_file_minutes = 0.015\n", dir);
  INFO(log);
  std::vector<std::string> files = test::files_in(dir, ".rgrec");
  std::sort(files.begin(), files.end());  // the names sort in time order
  REQUIRE(files.size() >= 3);
  std::vector<std::uint64_t> seqs;
  std::size_t frames = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    INFO(files[i]);
    const test::SessionContents s = test::read_session(files[i]);
    REQUIRE(s.opened);
    CHECK(s.issues.empty());
    // A full header: the session's id and this file's place in it, the configuration.
    CHECK(s.header.file_index == static_cast<int>(i));
    CHECK(s.header.session_id == std::filesystem::path(files[0]).stem().string());
    CHECK(!s.header.config_toml.empty());
    CHECK(s.header.camera.width == 96);
    REQUIRE(!s.events.empty());
    CHECK(s.events.front().kind == "session_start");
    CHECK((s.events.back().kind == "session_end") == (i + 1 == files.size()));  // the last file ends the session
    for (const auto& d : s.signals)
      if (d.has_frame) seqs.push_back(d.seq);
    frames += s.frames;
  }
  // Every frame's decision in exactly one file, in order: 1, 2, 3 ... as the source's frames.
  REQUIRE(seqs.size() == 100);
  for (std::size_t i = 0; i < seqs.size(); ++i) REQUIRE(seqs[i] == i + 1);
  CHECK(frames == 100);
  // A later file replays on its own.
  const std::string csv = test::temp_path("rec-rotate.csv");
  REQUIRE(test::run(test::respgatectl_path() + " replay " + files[1] + " --csv " + csv + " 2>/dev/null") == 0);
  CHECK(test::read_csv(csv).rows.size() == test::read_session(files[1]).frames);
}

TEST_CASE("retention: beyond recording.max_total_gb the oldest session files go first, never the current one") {
  const std::string dir = test::temp_path("rec-retain");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Three older sessions, 30 kB each, oldest first by modification time, and a file that is
  // no session file (never deleted).
  const auto now = std::filesystem::file_time_type::clock::now();
  for (int i = 0; i < 3; ++i) {
    const std::string path = dir + "/old" + std::to_string(i) + ".rgrec";
    test::write_file(path, std::string(30'000, 'x'));
    std::filesystem::last_write_time(path, now - std::chrono::hours(3 - i));
  }
  test::write_file(dir + "/notes.txt", std::string(100'000, 'n'));
  // 40 kB: at the start (the current file nearly empty) the two oldest must go.
  const std::string log = record_replay("rec-retain", 3.0, "[recording]\nmax_total_gb = 0.00004\n", dir);
  INFO(log);
  CHECK_FALSE(std::filesystem::exists(dir + "/old0.rgrec"));
  CHECK_FALSE(std::filesystem::exists(dir + "/old1.rgrec"));
  CHECK(std::filesystem::exists(dir + "/notes.txt"));
  const std::vector<std::string> files = test::files_in(dir, ".rgrec");
  // The current file is kept, whole, whatever its size.
  std::vector<std::string> sessions;
  for (const auto& f : files)
    if (f.find("/old") == std::string::npos) sessions.push_back(f);
  REQUIRE(sessions.size() == 1);
  const test::SessionContents s = test::read_session(sessions[0]);
  REQUIRE(s.opened);
  CHECK(s.events.back().kind == "session_end");
  // The oldest first, and the warning before the first deletion.
  const std::size_t warning = log.find("more than recording.max_total_gb");
  const std::size_t first = log.find("deleted the session file " + dir + "/old0.rgrec");
  const std::size_t second = log.find("deleted the session file " + dir + "/old1.rgrec");
  REQUIRE(warning != std::string::npos);
  REQUIRE(first != std::string::npos);
  REQUIRE(second != std::string::npos);
  CHECK(warning < first);
  CHECK(first < second);
  CHECK(log.find("warning: recording: the session files in " + dir) != std::string::npos);
}

TEST_CASE("retention: over 90 % of recording.max_total_gb warns, and deletes nothing yet") {
  const std::string dir = test::temp_path("rec-near");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (int i = 0; i < 2; ++i) test::write_file(dir + "/old" + std::to_string(i) + ".rgrec", std::string(30'000, 'x'));
  // 65 kB: the two older sessions take 92 % of it at the start.
  const std::string log = record_replay("rec-near", 1.0, "[recording]\nmax_total_gb = 0.000065\n", dir);
  INFO(log);
  CHECK(log.find("over 90 % of recording.max_total_gb") != std::string::npos);
  CHECK(log.find("deleted the session file") == std::string::npos);
  CHECK(std::filesystem::exists(dir + "/old0.rgrec"));
  CHECK(std::filesystem::exists(dir + "/old1.rgrec"));
}
