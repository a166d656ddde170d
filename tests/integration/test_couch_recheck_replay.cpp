// The live couch re-check on long fast replays of the phantom (respgated --replay-fast
// --replay-couch-check): a couch that does not move never holds the beam. A 30 s session is
// looped; the re-check period (0.55 s = 11 frames) does not divide the pass (600 frames), so
// each pass re-checks other frames of it. Counts, after the couch was first found, the
// decisions held by couch_moved (the re-check) or no_couch (the per-frame check), and prints
// them with the number of re-checks.
//   RESPGATE_COUCH_REPLAY_MINUTES=M sets the session time of every case (default: 30 minutes
//   for the static phantom at 160x160, 5 for the others: about a minute on an idle 2-core VM).
#include <catch2/catch.hpp>

#include <filesystem>
#include <regex>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {

constexpr double kPassS = 30.0;
constexpr double kFrameRateHz = 20.0;

double minutes_for(double default_minutes) {
  const char* s = std::getenv("RESPGATE_COUCH_REPLAY_MINUTES");
  return s != nullptr ? std::max(1.0, std::atof(s)) : default_minutes;
}

struct Outcome {
  std::uint64_t decisions = 0;    // with a frame, after the couch was first found
  std::uint64_t couch_holds = 0;  // of those, held by couch_moved or no_couch
  std::uint64_t moved_holds = 0;  // couch_moved alone
  std::uint64_t rechecks = 0, not_found = 0, times_held = 0;
  double wall_s = 0.0;
};

Outcome replay_with_recheck(const std::string& name, int size, bool breathing, double minutes) {
  Outcome out;
  const std::string session = test::temp_path(name + ".rgrec");
  const std::string still = breathing ? "" : "--thorax-mm 0 --abdomen-mm 0";
  REQUIRE(test::make_sim_session(session, kPassS, size, size, still));
  const std::string record_dir = test::temp_path(name + "-rec");
  std::filesystem::remove_all(record_dir);
  const std::string config = test::temp_path(name + ".toml");
  test::write_file(config, "[daemon]\nrealtime = false\ncouch_check_period_s = 0.55\n");
  const auto loops = static_cast<int>(std::ceil(minutes * 60.0 / kPassS));
  const int domain = 100 + static_cast<int>((getpid() + 41) % 100);
  const std::int64_t start = test::now_ns();
  test::ChildProcess daemon(
      {test::respgated_path(), "--config", config, "--replay", session, "--replay-fast", "--replay-loops",
       std::to_string(loops), "--replay-couch-check", "--arm-at-start", "--record-dir", record_dir},
      {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path(name + ".log"));
  REQUIRE(daemon.started());
  const int exit_code = daemon.wait_exit(std::chrono::seconds(900));  // it stops at the end of the file
  out.wall_s = static_cast<double>(test::now_ns() - start) * 1e-9;
  const std::string log = daemon.log();
  INFO("daemon log:\n" << log.substr(0, 3000));
  REQUIRE(exit_code == 0);
  REQUIRE(log.find("replay with the live couch re-check") != std::string::npos);

  std::smatch m;
  const std::regex summary("couch re-check: ([0-9]+) re-checks, ([0-9]+) found no couch, ([0-9]+) times held");
  REQUIRE(std::regex_search(log, m, summary));
  out.rechecks = std::stoull(m[1].str());
  out.not_found = std::stoull(m[2].str());
  out.times_held = std::stoull(m[3].str());

  const auto files = test::files_in(record_dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents s = test::read_session(files[0]);
  REQUIRE(s.opened);
  bool couch_found = false;
  for (const auto& sig : s.signals) {
    if (!sig.has_frame) continue;
    if (!couch_found && (sig.hold_reasons & kHoldNoCouch) == 0) couch_found = true;
    if (!couch_found) continue;
    ++out.decisions;
    out.couch_holds += (sig.hold_reasons & (kHoldCouchMoved | kHoldNoCouch)) != 0 ? 1 : 0;
    out.moved_holds += (sig.hold_reasons & kHoldCouchMoved) != 0 ? 1 : 0;
  }
  std::filesystem::remove_all(record_dir);
  std::filesystem::remove(session);
  return out;
}

void check_case(const std::string& name, int size, bool breathing, double default_minutes) {
  const double minutes = minutes_for(default_minutes);
  const Outcome o = replay_with_recheck(name, size, breathing, minutes);
  const double session_min = static_cast<double>(o.decisions) / kFrameRateHz / 60.0;
  std::printf(
      "couch-replay: %s phantom %dx%d, %.1f min of session time in %.1f s: %llu re-checks, %llu found no "
      "couch, %llu decisions held by the couch (couch_moved or no_couch) of %llu\n",
      breathing ? "breathing" : "static", size, size, session_min, o.wall_s,
      static_cast<unsigned long long>(o.rechecks), static_cast<unsigned long long>(o.not_found),
      static_cast<unsigned long long>(o.couch_holds), static_cast<unsigned long long>(o.decisions));
  INFO(name << ": " << o.rechecks << " re-checks, " << o.not_found << " without a couch, " << o.times_held
            << " times held; " << o.couch_holds << " couch holds in " << o.decisions << " decisions");
  CHECK(session_min >= 0.99 * minutes);
  // The re-check really ran: at least as often as the live daemon's (every 5 s of session time).
  CHECK(static_cast<double>(o.rechecks) >= session_min * 12.0);
  CHECK(o.times_held == 0);
  CHECK(o.moved_holds == 0);
  CHECK(o.couch_holds == 0);
}

}  // namespace

TEST_CASE("a static phantom replayed fast with the live couch re-check: no couch holds at 160x160") {
  check_case("couch-static-160", 160, false, 30.0);
}

TEST_CASE("a breathing phantom replayed fast with the live couch re-check: no couch holds at 160x160") {
  check_case("couch-breathing-160", 160, true, 5.0);
}

TEST_CASE("a static phantom replayed fast with the live couch re-check: no couch holds at 200x200") {
  check_case("couch-static-200", 200, false, 5.0);
}

TEST_CASE("a breathing phantom replayed fast with the live couch re-check: no couch holds at 200x200") {
  check_case("couch-breathing-200", 200, true, 5.0);
}
