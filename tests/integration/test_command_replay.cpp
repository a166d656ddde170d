// Commands are recorded and replayed: respgated on the phantom, disarmed; the window and the
// surrogate changed by command while disarmed, armed, a refused command, disarmed, a phase
// window, armed again; the session file holds every command with its answer and the frame
// before which it was applied, and both replays of that file (`respgatectl replay` offline and
// `respgated --replay`) re-apply the commands before the same frames: their decisions equal the
// recorded ones for every frame.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <optional>

#include "command_operator.hpp"
#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {

using test::now_ns;

// No frame timeouts or couch re-checks during the test (their holds depend on thread timing,
// which no replay reproduces); frames recorded, so that the file can be replayed.
const char* kConfig = R"(
[daemon]
room_id = "creplay"
realtime = false
frame_timeout_periods = 5.0
couch_check_period_s = 600.0
[recording]
frames = true
[sim]
rate_bpm = 20.0
abdomen_amplitude_mm = 10.0
thorax_amplitude_mm = 6.0
seed = 3
[gate]
window_lower = -1.0
window_upper = 4.0
required_regular_cycles = 2
)";

void pause_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

// Every recorded decision on a frame against the replay CSV's row of that frame.
void compare(const test::SessionContents& recorded, const test::Csv& csv, const char* what) {
  INFO(what);
  const int seq_col = csv.column("seq"), beam = csv.column("beam_enable"), hold = csv.column("hold_reasons");
  const int signal = csv.column("gating_signal");
  REQUIRE(seq_col >= 0);
  std::map<std::uint64_t, std::size_t> rows;
  for (std::size_t i = 0; i < csv.rows.size(); ++i)
    rows[std::stoull(csv.rows[i][static_cast<std::size_t>(seq_col)])] = i;
  std::size_t compared = 0, overruns = 0;
  std::uint64_t stalled_at = 0;
  for (const auto& s : recorded.signals) {
    if (!s.has_frame) continue;
    // A stall of the live daemon (a loaded machine: its processing thread missed a beat) makes
    // its gate re-qualify; a replay has no stalls, so from there on the two rightly differ.
    if ((s.hold_reasons & kHoldRequalifying) != 0) {
      stalled_at = s.seq;
      break;
    }
    const auto it = rows.find(s.seq);
    REQUIRE(it != rows.end());
    const auto& row = csv.rows[it->second];
    INFO("frame " << s.seq);
    // processing_overrun is the live daemon's own verdict on its timing, not an input a replay
    // has: compared without it (and counted).
    const std::uint32_t live = s.hold_reasons & ~static_cast<std::uint32_t>(kHoldOverrun);
    if (live != s.hold_reasons) ++overruns;
    CHECK(live == std::stoul(row[static_cast<std::size_t>(hold)]));
    if (live == s.hold_reasons) CHECK(s.beam_enable == (row[static_cast<std::size_t>(beam)] == "1"));
    const double g = s.gating_signal, g_ref = std::stod(row[static_cast<std::size_t>(signal)]);
    CHECK(((std::isnan(g) && std::isnan(g_ref)) || g == g_ref));
    ++compared;
  }
  std::printf("command replay (%s): %zu recorded decisions compared, %zu with processing_overrun\n", what, compared,
              overruns);
  if (stalled_at != 0) {
    std::printf("command replay (%s): the live daemon stalled at frame %llu (re-qualifying): compared up to there\n",
                what, static_cast<unsigned long long>(stalled_at));
    CHECK(compared > 0);
  } else {
    CHECK(compared > 300);
  }
}

}  // namespace

TEST_CASE("a session whose window and surrogate were changed by command replays decision for decision") {
  const int domain = 100 + static_cast<int>((getpid() + 37) % 100);
  const std::string config_path = test::temp_path("creplay.toml");
  test::write_file(config_path, kConfig);
  const std::string record_dir = test::temp_path("creplay-rec");
  std::filesystem::remove_all(record_dir);
  test::ChildProcess daemon({test::respgated_path(), "--config", config_path, "--record-dir", record_dir},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("creplay.log"));
  REQUIRE(daemon.started());
  test::CommandOperator op("creplay", "replay-test", domain);
  const std::int64_t match_end = now_ns() + 20'000'000'000;
  while ((op.commands.matched_subscriptions() == 0 || op.acks.matched_publications() == 0) && now_ns() < match_end)
    pause_s(0.01);
  REQUIRE(op.commands.matched_subscriptions() > 0);
  pause_s(1.5);

  const auto accepted = [](const std::optional<respgate_v1_CommandAck>& a) { return a && a->accepted; };
  CHECK(accepted(op.send("set_amplitude_window", -0.5, 3.0)));
  CHECK(accepted(op.send("set_surrogate", 0, 0, "thorax", "displacement_mm")));
  CHECK(accepted(op.send("arm")));
  pause_s(9.0);  // learning on the new surrogate, then gating
  const auto refused = op.send("set_amplitude_window", -2.0, 2.0);
  REQUIRE(refused);
  CHECK_FALSE(refused->accepted);
  CHECK(accepted(op.send("disarm")));
  CHECK(accepted(op.send("set_surrogate", 0, 0, "abdomen", "displacement_mm")));
  CHECK(accepted(op.send("set_phase_window", 0.3, 0.6)));
  pause_s(1.0);
  CHECK(accepted(op.send("arm")));
  pause_s(9.0);
  daemon.signal(SIGTERM);
  REQUIRE(daemon.wait_exit(std::chrono::seconds(15)) == 0);
  INFO("daemon log:\n" << daemon.log());

  const auto files = test::files_in(record_dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents recorded = test::read_session(files[0]);
  REQUIRE(recorded.opened);
  CHECK(recorded.issues.empty());
  std::size_t commands = 0, accepted_events = 0, with_seq = 0;
  for (const auto& e : recorded.events) {
    if (e.kind == "session_start") CHECK(e.json.find("\"armed\":false") != std::string::npos);
    if (e.kind == "session_end") CHECK(e.counter("frames_not_recorded") == 0);
    if (e.kind != "command") continue;
    ++commands;
    INFO(e.json);
    CHECK(e.json.find("\"issuer\":\"replay-test\"") != std::string::npos);
    if (e.json.find("\"accepted\":true") != std::string::npos) ++accepted_events;
    if (e.counters.count("before_seq")) ++with_seq;
  }
  CHECK(commands == 8);
  CHECK(accepted_events == 7);
  CHECK(with_seq == 8);  // every one applied (or refused) by processing, before a frame
  bool refused_recorded = false;
  for (const auto& e : recorded.events)
    refused_recorded =
        refused_recorded || e.json.find("\"reason\":\"the gate is armed: disarm first\"") != std::string::npos;
  CHECK(refused_recorded);

  // Offline.
  const std::string csv_path = test::temp_path("creplay.csv");
  REQUIRE(test::run(test::respgatectl_path() + " replay " + files[0] + " --config " + config_path + " --csv " +
                    csv_path + " 2>" + csv_path + ".log") == 0);
  INFO(test::read_file(csv_path + ".log"));
  const test::Csv csv = test::read_csv(csv_path);
  compare(recorded, csv, "respgatectl replay");
  // Not a replay that ignored them: the commanded window is in the rows, and the gate was armed
  // (the file says the session started disarmed: only the recorded arm can have armed it).
  const int lower = csv.column("window_lower"), hold = csv.column("hold_reasons");
  REQUIRE(lower >= 0);
  bool saw_window = false, saw_armed = false;
  for (const auto& row : csv.rows) {
    saw_window = saw_window || row[static_cast<std::size_t>(lower)] == "-0.5";
    saw_armed = saw_armed || (std::stoul(row[static_cast<std::size_t>(hold)]) & kHoldNotArmed) == 0;
  }
  CHECK(saw_window);
  CHECK(saw_armed);

  // respgated --replay of the same file, as fast as it goes: it records what it decided.
  const std::string replay_dir = test::temp_path("creplay-rec2");
  std::filesystem::remove_all(replay_dir);
  test::ChildProcess replay({test::respgated_path(), "--config", config_path, "--replay", files[0], "--replay-fast",
                             "--record-dir", replay_dir},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("creplay-replay.log"));
  REQUIRE(replay.started());
  REQUIRE(replay.wait_exit(std::chrono::seconds(120)) == 0);
  INFO("replaying daemon log:\n" << replay.log());
  const auto replayed_files = test::files_in(replay_dir, ".rgrec");
  REQUIRE(replayed_files.size() == 1);
  const test::SessionContents replayed = test::read_session(replayed_files[0]);
  REQUIRE(replayed.opened);
  compare(replayed, csv, "respgated --replay");
  std::size_t replayed_commands = 0;
  for (const auto& e : replayed.events)
    if (e.kind == "command" && e.json.find("\"replayed\":true") != std::string::npos) ++replayed_commands;
  CHECK(replayed_commands == 7);
}
