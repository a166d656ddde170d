// Replay-driven soak: a recorded session looped through respgated as fast as it
// goes, for RESPGATE_SOAK_SECONDS of wall time (default 30: with the reference run, about 70 s of
// the CI budget; set it to hours for a real soak).
// Checks, at the end:
//   - resident memory stays flat after the warm-up, and no file descriptor leaks;
//   - no frame is dropped and every counter adds up (received, processed, published,
//     recorded);
//   - every decision equals the offline reference run (`respgatectl replay --loops N`) of the
//     same passes, bit for bit (from the daemon's own recording of the soak).
// Prints the session time covered and the resident memory at start and end.
#include <catch2/catch.hpp>

#include <dirent.h>

#include <cmath>
#include <filesystem>
#include <regex>

#include "daemon_process.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {

constexpr double kPassS = 30.0;  // the recorded session, looped
constexpr int kWidth = 160, kHeight = 160;
constexpr std::uint64_t kFramesPerPass = 600;

double soak_seconds() {
  const char* s = std::getenv("RESPGATE_SOAK_SECONDS");
  return s != nullptr ? std::max(10.0, std::atof(s)) : 30.0;
}

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

int open_fds(pid_t pid) {
  int n = 0;
  if (DIR* d = opendir(("/proc/" + std::to_string(pid) + "/fd").c_str())) {
    while (dirent* e = readdir(d)) n += e->d_name[0] != '.' ? 1 : 0;
    closedir(d);
  }
  return n;
}

// The numbers of a log line such as "stopped: 5 frames received, 0 dropped, ...".
std::vector<std::uint64_t> numbers_after(const std::string& log, const std::string& marker) {
  std::vector<std::uint64_t> out;
  const auto at = log.find(marker);
  if (at == std::string::npos) return out;
  const std::string line = log.substr(at, log.find('\n', at) - at);
  const std::regex number("\\b[0-9]+\\b");
  for (auto it = std::sregex_iterator(line.begin(), line.end(), number); it != std::sregex_iterator(); ++it)
    out.push_back(std::stoull(it->str()));
  return out;
}

}  // namespace

TEST_CASE(
    "a session looped through respgated for a long time: flat memory, no leaks, no loss, the reference's decisions") {
  const std::string session = test::temp_path("soak.rgrec");
  REQUIRE(test::make_sim_session(session, kPassS, kWidth, kHeight));
  const std::string record_dir = test::temp_path("soak-rec");
  std::filesystem::remove_all(record_dir);
  const std::string config = test::temp_path("soak.toml");
  test::write_file(config, "[daemon]\nrealtime = false\n");

  const int domain = 100 + static_cast<int>(getpid() % 100);
  test::ChildProcess daemon({test::respgated_path(), "--config", config, "--replay", session, "--replay-fast",
                             "--replay-loops", "0", "--arm-at-start", "--record-dir", record_dir},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("soak.log"));
  REQUIRE(daemon.started());

  const double wall_s = soak_seconds();
  struct Sample {
    double t_s;
    long rss_kib;
    int fds;
  };
  std::vector<Sample> samples;
  const std::int64_t start = test::now_ns();
  while (true) {
    std::this_thread::sleep_for(std::chrono::seconds(1));  // the first sample once it runs
    const double t = static_cast<double>(test::now_ns() - start) * 1e-9;
    if (t >= wall_s) break;
    samples.push_back({t, rss_kib(daemon.pid()), open_fds(daemon.pid())});
  }
  daemon.signal(SIGTERM);
  const int exit_code = daemon.wait_exit(std::chrono::seconds(30));
  const std::string log = daemon.log();
  INFO("daemon log:\n" << log.substr(0, 4000));
  REQUIRE(exit_code == 0);
  REQUIRE(samples.size() >= 8);
  REQUIRE(samples.front().rss_kib > 0);

  // Memory and descriptors: after the warm-up (the first quarter), flat.
  const std::size_t warm = samples.size() / 4;
  long rss_min = samples[warm].rss_kib, rss_max = rss_min;
  for (std::size_t i = warm; i < samples.size(); ++i) {
    rss_min = std::min(rss_min, samples[i].rss_kib);
    rss_max = std::max(rss_max, samples[i].rss_kib);
    CHECK(samples[i].fds == samples[warm].fds);
  }
  const long rss_start = samples.front().rss_kib, rss_warm = samples[warm].rss_kib, rss_end = samples.back().rss_kib;
  INFO("RSS " << rss_start << " kiB at start, " << rss_warm << " after warm-up, " << rss_end << " at the end (max "
              << rss_max << ")");
  CHECK(rss_max - rss_warm < 4096);  // no growth beyond allocator noise (4 MiB)
  CHECK(rss_end - rss_warm < 4096);

  // Counters: "stopped: R frames received, D dropped, P processed, W decisions published (M
  // without a frame), X results dropped, L frames decided late".
  const auto stopped = numbers_after(log, "stopped:");
  REQUIRE(stopped.size() >= 7);
  const std::uint64_t received = stopped[0], dropped = stopped[1], processed = stopped[2], published = stopped[3];
  const std::uint64_t without_frame = stopped[4], results_dropped = stopped[5], late = stopped[6];
  CHECK(dropped == 0);
  CHECK(results_dropped == 0);
  CHECK(late == 0);
  CHECK(received >= processed);
  CHECK(received - processed <= 8);                   // at most the frame pool's slots, in flight when it stopped
  CHECK(published == processed + without_frame + 1);  // + the shutdown hold
  const auto recorded = numbers_after(log, "recording:");
  REQUIRE(recorded.size() >= 5);
  CHECK(recorded[0] == published);            // decisions recorded
  CHECK(recorded[recorded.size() - 3] == 0);  // decisions not recorded

  // The decisions, against the offline reference of as many passes.
  const auto files = test::files_in(record_dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents s = test::read_session(files[0]);
  REQUIRE(s.opened);
  CHECK(s.issues.empty());
  const std::uint64_t passes = (processed + kFramesPerPass - 1) / kFramesPerPass;
  const std::string reference_path = test::temp_path("soak-ref.csv");
  REQUIRE(test::run(test::respgatectl_path() + " replay " + session + " --loops " + std::to_string(passes) + " --csv " +
                    reference_path + " 2>/dev/null") == 0);
  const test::Csv reference = test::read_csv(reference_path);
  const auto beam = static_cast<std::size_t>(reference.column("beam_enable"));
  const auto hold = static_cast<std::size_t>(reference.column("hold_reasons"));
  const auto gating = static_cast<std::size_t>(reference.column("gating_signal"));
  std::uint64_t compared = 0, mismatched = 0, beam_on = 0;
  for (const auto& sig : s.signals) {
    if (!sig.has_frame) continue;
    const std::uint64_t seq = sig.seq;
    REQUIRE(seq == compared + 1);  // every frame, in order
    REQUIRE(seq <= reference.rows.size());
    const auto& row = reference.rows[seq - 1];
    const double g = sig.gating_signal, g_ref = std::stod(row[gating]);
    const bool same = sig.beam_enable == (row[beam] == "1") && sig.hold_reasons == std::stoul(row[hold]) &&
                      ((std::isnan(g) && std::isnan(g_ref)) || g == g_ref);
    if (!same && mismatched++ < 5)
      FAIL_CHECK("frame " << seq << " differs from the reference: beam " << sig.beam_enable << " / " << row[beam]
                          << ", hold " << sig.hold_reasons << " / " << row[hold] << ", gating signal " << g << " / "
                          << g_ref);
    beam_on += sig.beam_enable ? 1 : 0;
    ++compared;
  }
  CHECK(compared == processed);
  CHECK(mismatched == 0);
  CHECK(beam_on > 0);  // the gate opens in every pass once it has learnt the cycles again

  const double session_min = static_cast<double>(processed) / 20.0 / 60.0;
  std::printf(
      "soak: %.0f s wall, %llu frames (%.1f min of session time, %llu passes of %.0f s, %dx%d), "
      "%.0f frames/s; RSS %ld kiB at start, %ld after warm-up, %ld at the end (max %ld); %d fds; "
      "%llu decisions equal to the reference\n",
      wall_s, static_cast<unsigned long long>(processed), session_min, static_cast<unsigned long long>(passes), kPassS,
      kWidth, kHeight, static_cast<double>(processed) / wall_s, rss_start, rss_warm, rss_end, rss_max,
      samples.back().fds, static_cast<unsigned long long>(compared));
}
