// Replay: a session file of the phantom played offline by `respgatectl replay` and
// by respgated.
//   - the offline replay writes one row per frame, with every column replay_csv.hpp lists, and two
//     runs give byte-identical CSV;
//   - respgated replaying the file (real-time pacing, armed at start) publishes over DDS and
//     records exactly the offline replay's decisions, frame by frame;
//   - a file cut off mid-record still replays up to its last whole record.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <set>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {

constexpr double kSessionS = 24.0;
constexpr std::size_t kFrames = 480;  // 24 s at 20 Hz: the gate opens after about 16 s

const std::string& session_file() {
  static const std::string path = [] {
    const std::string p = test::temp_path("replay.rgrec");
    REQUIRE(test::make_sim_session(p, kSessionS, 200, 200));
    return p;
  }();
  return path;
}

int replay_to_csv(const std::string& session, const std::string& csv, const std::string& extra = "") {
  return test::run(test::respgatectl_path() + " replay " + session + " --csv " + csv + " " + extra + " 2>" + csv +
                   ".log");
}

}  // namespace

TEST_CASE("respgatectl replay writes one row per frame and is deterministic") {
  const std::string a = test::temp_path("replay-a.csv"), b = test::temp_path("replay-b.csv");
  REQUIRE(replay_to_csv(session_file(), a) == 0);
  REQUIRE(replay_to_csv(session_file(), b) == 0);
  const auto bytes_a = test::read_bytes(a);
  CHECK(!bytes_a.empty());
  CHECK(bytes_a == test::read_bytes(b));

  const test::Csv csv = test::read_csv(a);
  for (const char* column : {"seq", "t_ns", "thorax.displacement_mm", "thorax.volume_ml", "abdomen.displacement_mm",
                             "abdomen.volume_ml", "gating_signal", "phase", "breathing_type", "beam_enable",
                             "hold_reasons", "truth.abdomen.displacement_mm", "truth.phase"}) {
    INFO(column);
    CHECK(csv.column(column) >= 0);
  }
  REQUIRE(csv.rows.size() == kFrames);
  const int seq = csv.column("seq"), beam = csv.column("beam_enable"), hold = csv.column("hold_reasons");
  const int type = csv.column("breathing_type"), truth = csv.column("truth.abdomen.displacement_mm");
  std::size_t beam_on = 0;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const auto& row = csv.rows[i];
    REQUIRE(row.size() == csv.columns.size());
    CHECK(std::stoull(row[static_cast<std::size_t>(seq)]) == i + 1);
    const bool on = row[static_cast<std::size_t>(beam)] == "1";
    beam_on += on ? 1 : 0;
    // beam_enable is 1 exactly when no reason holds.
    CHECK(on == (std::stoul(row[static_cast<std::size_t>(hold)]) == 0));
    CHECK(std::set<std::string>{"chest", "abdominal", "unknown"}.count(row[static_cast<std::size_t>(type)]) == 1);
    CHECK(!row[static_cast<std::size_t>(truth)].empty());
  }
  INFO(beam_on << " of " << csv.rows.size() << " frames with the beam on");
  CHECK(beam_on > 0);  // armed from the first frame: the gate opens once it has learnt

  // Disarmed, nothing is ever enabled.
  const std::string c = test::temp_path("replay-c.csv");
  REQUIRE(replay_to_csv(session_file(), c, "--disarmed") == 0);
  for (const auto& row : test::read_csv(c).rows)
    CHECK((std::stoul(row[static_cast<std::size_t>(hold)]) & kHoldNotArmed) != 0);
}

TEST_CASE("respgated replaying a session publishes and records exactly the offline replay's decisions") {
  const std::string reference_path = test::temp_path("replay-ref.csv");
  REQUIRE(replay_to_csv(session_file(), reference_path) == 0);
  const test::Csv reference = test::read_csv(reference_path);
  REQUIRE(reference.rows.size() == kFrames);
  const auto col = [&](const char* name) { return static_cast<std::size_t>(reference.column(name)); };

  const int domain = 100 + static_cast<int>(getpid() % 100);
  ipc::Participant participant(ipc::Partition::room("room1"), static_cast<dds_domainid_t>(domain));
  const auto qos = ipc::qos::decision_reader(std::chrono::milliseconds(50));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());

  const std::string record_dir = test::temp_path("replay-rec");
  std::filesystem::remove_all(record_dir);
  test::ChildProcess daemon(
      {test::respgated_path(), "--replay", session_file(), "--arm-at-start", "--record-dir", record_dir},
      {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("replay-daemon.log"));
  REQUIRE(daemon.started());
  std::map<std::uint64_t, respgate_v1_GatingDecision> framed;  // by frame_seq, decisions on frames
  const std::int64_t start = test::now_ns();
  int exit_code = -2;
  while (test::now_ns() - start < 60'000'000'000) {
    decisions.take_each(std::chrono::milliseconds(20),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                          if ((d.hold_reasons & kHoldShuttingDown) == 0) framed[d.frame_seq] = d;
                        });
    int status = 0;
    if (waitpid(daemon.pid(), &status, WNOHANG) == daemon.pid()) {
      exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      break;
    }
  }
  INFO("daemon log:\n" << daemon.log());
  REQUIRE(exit_code == 0);  // the file ended: the daemon stops by itself

  // Every decision that arrived over DDS equals the offline one. Decisions are keep-last-1 by
  // design (the newest one is what counts), so on a loaded machine one can be overtaken by the
  // next before this reader takes it; the recording below holds every one.
  CHECK(framed.size() >= kFrames * 95 / 100);
  std::size_t compared = 0;
  for (const auto& row : reference.rows) {
    const auto it = framed.find(std::stoull(row[col("seq")]));
    if (it == framed.end()) continue;
    INFO("frame " << it->first);
    CHECK(it->second.beam_enable == (row[col("beam_enable")] == "1"));
    CHECK(it->second.hold_reasons == std::stoul(row[col("hold_reasons")]));
    CHECK(it->second.gating_signal == static_cast<float>(std::stod(row[col("gating_signal")])));
    ++compared;
  }
  CHECK(compared == framed.size());

  // The daemon's own recording of the replay: the same decisions, exactly (double precision).
  const auto files = test::files_in(record_dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents recorded = test::read_session(files[0]);
  REQUIRE(recorded.opened);
  CHECK(recorded.issues.empty());
  CHECK(recorded.header.source.kind == "replay");
  std::size_t matched = 0;
  for (const auto& s : recorded.signals) {
    if (!s.has_frame) continue;
    const std::uint64_t seq = s.seq;
    REQUIRE(seq >= 1);
    REQUIRE(seq <= kFrames);
    const auto& row = reference.rows[seq - 1];
    INFO("frame " << seq);
    CHECK(s.beam_enable == (row[col("beam_enable")] == "1"));
    CHECK(s.hold_reasons == std::stoul(row[col("hold_reasons")]));
    const double g = s.gating_signal, g_ref = std::stod(row[col("gating_signal")]);
    CHECK(((std::isnan(g) && std::isnan(g_ref)) || g == g_ref));
    ++matched;
  }
  CHECK(matched == kFrames);
}

TEST_CASE("a session file cut off mid-record replays up to its last whole record") {
  const auto bytes = test::read_bytes(session_file());
  REQUIRE(bytes.size() > 1000);
  // Cut in the middle of frame 100's record (each FRAME + TRUTH is the same size).
  const std::size_t per_frame = (bytes.size() - 200) / kFrames;
  const std::string cut = test::temp_path("replay-cut.rgrec");
  {
    std::ofstream out(cut, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(per_frame * 100 + per_frame / 2));
  }
  const std::string csv_path = test::temp_path("replay-cut.csv");
  REQUIRE(replay_to_csv(cut, csv_path) == 0);
  const test::Csv csv = test::read_csv(csv_path);
  CHECK(csv.rows.size() >= 98);
  CHECK(csv.rows.size() <= 100);
  const std::string log = test::read_file(csv_path + ".log");
  INFO(log);
  CHECK(log.find("byte ") != std::string::npos);  // the cut is reported with its offset
}
