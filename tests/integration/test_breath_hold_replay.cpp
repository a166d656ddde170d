// Breath-hold gating end to end: respgated on the phantom's breath-hold session
// (sim.breathing = "breath_hold"), the band set by command, a command refused for the clinical
// limits and one refused while armed, armed through a hold, then a reference hold sets the
// band. The session file records the mode and the breath-hold state of every decision, and
// both replays (`respgatectl replay` offline, `respgated --replay`) reproduce every decision
// bit for bit: hold mask, beam, level, band, state, hold time and count.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <map>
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

// Free breathing for 12 s at 20 /min (two regular cycles teach the baseline), then holds of
// 20 s at +10 mm with 18 s of breathing between. No frame timeouts or couch re-checks (their
// holds depend on thread timing, which no replay reproduces); frames recorded for the replays.
const char* kConfig = R"(
[daemon]
room_id = "bhold"
realtime = false
frame_timeout_periods = 5.0
couch_check_period_s = 600.0
[recording]
frames = true
[sim]
breathing = "breath_hold"
breath_hold_start_s = 12.0
rate_bpm = 20.0
seed = 5
[gate]
mode = "breath_hold"
required_regular_cycles = 2
)";

void pause_until(std::int64_t start_ns, double session_s) {
  const std::int64_t until = start_ns + static_cast<std::int64_t>(session_s * 1e9);
  while (now_ns() < until) std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

double cell_number(const std::string& text) { return text == "nan" ? std::nan("") : std::stod(text); }
bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

// Every recorded decision on a frame against the replay CSV's row of that frame; returns how
// many were compared (up to a stall of the live daemon, from which a replay rightly differs).
std::size_t compare(const test::SessionContents& recorded, const test::Csv& csv, const char* what) {
  INFO(what);
  const auto col = [&](const char* name) {
    const int c = csv.column(name);
    REQUIRE(c >= 0);
    return static_cast<std::size_t>(c);
  };
  const std::size_t seq = col("seq"), beam = col("beam_enable"), hold = col("hold_reasons"),
                    signal = col("gating_signal"), lower = col("window_lower"), upper = col("window_upper"),
                    mode = col("gate_mode"), state = col("breath_hold_state"), hold_s = col("hold_time_s"),
                    left_s = col("hold_time_left_s"), holds = col("breath_holds");
  std::map<std::uint64_t, std::size_t> rows;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) rows[std::stoull(csv.rows[i][seq])] = i;
  std::size_t compared = 0;
  for (const auto& s : recorded.signals) {
    if (!s.has_frame) continue;
    if ((s.hold_reasons & kHoldRequalifying) != 0) {
      std::printf("breath-hold replay (%s): the live daemon stalled at frame %llu: compared up to there\n", what,
                  static_cast<unsigned long long>(s.seq));
      break;
    }
    const auto it = rows.find(s.seq);
    REQUIRE(it != rows.end());
    const auto& row = csv.rows[it->second];
    INFO("frame " << s.seq);
    // processing_overrun is the live daemon's verdict on its own timing, no input a replay has.
    const std::uint32_t live = s.hold_reasons & ~static_cast<std::uint32_t>(kHoldOverrun);
    REQUIRE(live == std::stoul(row[hold]));
    if (live == s.hold_reasons) REQUIRE(s.beam_enable == (row[beam] == "1"));
    REQUIRE(same(s.gating_signal, cell_number(row[signal])));
    REQUIRE(same(s.window_lower, cell_number(row[lower])));
    REQUIRE(same(s.window_upper, cell_number(row[upper])));
    REQUIRE(s.gate_mode == row[mode]);
    REQUIRE(s.breath_hold_state == row[state]);
    REQUIRE(s.hold_time_s == cell_number(row[hold_s]));
    REQUIRE(s.hold_time_left_s == cell_number(row[left_s]));
    REQUIRE(s.breath_holds == std::stoul(row[holds]));
    ++compared;
  }
  std::printf("breath-hold replay (%s): %zu recorded decisions compared bit for bit\n", what, compared);
  return compared;
}

}  // namespace

TEST_CASE("a breath-hold session with its band and reference commands replays decision for decision") {
  const int domain = 100 + static_cast<int>((getpid() + 53) % 100);
  const std::string config_path = test::temp_path("bhold.toml");
  test::write_file(config_path, kConfig);
  const std::string record_dir = test::temp_path("bhold-rec");
  std::filesystem::remove_all(record_dir);
  const std::int64_t started_ns = now_ns();
  test::ChildProcess daemon({test::respgated_path(), "--config", config_path, "--record-dir", record_dir},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("bhold.log"));
  REQUIRE(daemon.started());
  test::CommandOperator op("bhold", "bhold-test", domain);
  const std::int64_t match_end = now_ns() + 20'000'000'000;
  while ((op.commands.matched_subscriptions() == 0 || op.acks.matched_publications() == 0) && now_ns() < match_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  REQUIRE(op.commands.matched_subscriptions() > 0);

  const auto accepted = [](const std::optional<respgate_v1_CommandAck>& a) { return a && a->accepted; };
  const auto refused = op.send("set_breath_hold_window", 5.0, 20.0);  // wider than 8 mm
  REQUIRE(refused);
  CHECK_FALSE(refused->accepted);
  CHECK(std::string(ipc::bounded_view(refused->reason)).find("limits.breath_hold_max_width_mm") != std::string::npos);
  const auto band = op.send("set_breath_hold_window", 7.5, 12.5);
  REQUIRE(accepted(band));
  CHECK(std::string(ipc::bounded_view(band->mode)) == "breath_hold");
  CHECK(band->breath_hold_lower == 7.5);
  CHECK(accepted(op.send("arm")));
  pause_until(started_ns, 38.0);  // through the first hold (session 12 .. 36 s)
  const auto while_armed = op.send("set_breath_hold_reference");
  REQUIRE(while_armed);
  CHECK_FALSE(while_armed->accepted);
  CHECK(accepted(op.send("disarm")));
  const auto reference = op.send("set_breath_hold_reference");
  REQUIRE(accepted(reference));
  CHECK(reference->breath_hold_reference_pending);
  CHECK(accepted(op.send("arm")));
  pause_until(started_ns, 72.0);  // the second hold (session 54 .. 78 s) sets the band and gates
  daemon.signal(SIGTERM);
  REQUIRE(daemon.wait_exit(std::chrono::seconds(15)) == 0);
  INFO("daemon log:\n" << daemon.log());
  CHECK(daemon.log().find("breath-hold gating: ") != std::string::npos);  // the summary at the end

  const auto files = test::files_in(record_dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents recorded = test::read_session(files[0]);
  REQUIRE(recorded.opened);
  CHECK(recorded.issues.empty());
  // What the live gate did: beam on only settled in the band, the reference band taken.
  std::size_t on = 0, in_window = 0, pending = 0;
  double last_lower = 0.0;
  std::uint32_t holds = 0;
  for (const auto& s : recorded.signals) {
    if (!s.has_frame) continue;
    CHECK(s.gate_mode == "breath_hold");
    if (s.beam_enable) {
      ++on;
      CHECK(s.breath_hold_state == "in_window");
      CHECK(s.gating_signal >= s.window_lower);
      CHECK(s.gating_signal <= s.window_upper);
    }
    in_window += s.breath_hold_state == "in_window" ? 1 : 0;
    pending += (s.hold_reasons & kHoldTakingReference) != 0 ? 1 : 0;
    last_lower = s.window_lower;
    holds = s.breath_holds;
  }
  std::printf(
      "breath-hold daemon session: %zu frames beam on, %zu in_window, %zu taking the reference, band from "
      "the reference [%g, %g], %u holds counted\n",
      on, in_window, pending, last_lower, last_lower + 4.0, holds);
  CHECK(on > 100);
  CHECK(pending > 0);
  CHECK(last_lower != 7.5);  // the reference hold set the band: its mean - 2
  CHECK(std::abs(last_lower - 8.0) < 1.0);
  std::size_t commands = 0, accepted_events = 0;
  for (const auto& e : recorded.events) {
    if (e.kind != "command") continue;
    ++commands;
    if (e.json.find("\"accepted\":true") != std::string::npos) ++accepted_events;
  }
  CHECK(commands == 7);
  CHECK(accepted_events == 5);

  // Offline.
  const std::string csv_path = test::temp_path("bhold.csv");
  REQUIRE(test::run(test::respgatectl_path() + " replay " + files[0] + " --config " + config_path + " --csv " +
                    csv_path + " 2>" + csv_path + ".log") == 0);
  INFO(test::read_file(csv_path + ".log"));
  const test::Csv csv = test::read_csv(csv_path);
  CHECK(compare(recorded, csv, "respgatectl replay") > 300);

  // respgated --replay of the same file, as fast as it goes: it records what it decided.
  const std::string replay_dir = test::temp_path("bhold-rec2");
  std::filesystem::remove_all(replay_dir);
  test::ChildProcess replay({test::respgated_path(), "--config", config_path, "--replay", files[0], "--replay-fast",
                             "--record-dir", replay_dir},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("bhold-replay.log"));
  REQUIRE(replay.started());
  REQUIRE(replay.wait_exit(std::chrono::seconds(120)) == 0);
  INFO("replaying daemon log:\n" << replay.log());
  const auto replayed_files = test::files_in(replay_dir, ".rgrec");
  REQUIRE(replayed_files.size() == 1);
  const test::SessionContents replayed = test::read_session(replayed_files[0]);
  REQUIRE(replayed.opened);
  CHECK(compare(replayed, csv, "respgated --replay") > 300);
}
