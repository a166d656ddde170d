// respgate-linac trusts only its own room's daemon, against the real processes:
//   - a frozen respgated (SIGSTOP) drops the permit by its own writer's lost liveliness (lease
//     three frame periods, 150 ms), before the longest deadline (300 ms), although another
//     room's writer keeps writing on the same domain (a topic-wide alive count would have hidden
//     the loss until the deadline); after SIGCONT the permit stays off for at least a breathing
//     period and comes back only once the daemon's gate re-qualified;
//   - a second writer for the room holds (conflict) and never keeps the permit on for a
//     frozen daemon;
//   - a writer that is not a daemon (reports no qualification) never turns the permit on;
//   - decisions that arrive made longer ago than the deadline (by the wall clocks) are refused;
//   - the deadline is bounded, and NaN or infinities are refused by every tool.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdio>
#include <ctime>
#include <sstream>
#include <thread>
#include <utility>

#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"
#include "linac_log.hpp"

using namespace respgate;

namespace {

constexpr double kLongestDeadlineMs = 300.0;
constexpr double kBreathingPeriodS = 4.0;  // sim.rate_bpm = 15 below

std::string linac_path() { return test::binary_dir() + "/daemon/respgate-linac/respgate-linac"; }

// A writer of enabling decisions at 20 Hz with the daemon's QoS: another room's daemon, an
// attacker, or a second writer for the room. It reports no qualification
// (qualified_since_seq 0), as a writer that does not run the gate.
class FakeWriter {
 public:
  // made_before_ms: how long before its write each decision claims to have been made.
  FakeWriter(int domain, std::string room, std::int64_t made_before_ms = 0)
      : participant_(ipc::Partition::room(room), static_cast<dds_domainid_t>(domain)),
        room_(std::move(room)),
        made_before_ns_(made_before_ms * 1'000'000) {
    qos_ = ipc::qos::decision_writer(std::chrono::milliseconds(50));
    writer_ = std::make_unique<ipc::Writer<respgate_v1_GatingDecision>>(participant_, qos_.get());
  }
  ~FakeWriter() { stop(); }
  void start() {
    running_ = true;
    thread_ = std::thread([this] {
      while (running_) {
        respgate_v1_GatingDecision d{};
        ipc::copy_bounded(d.room_id, room_);
        d.decision_seq = ++seq_;
        d.frame_seq = seq_;
        d.decision_ns = test::now_ns();
        d.decision_utc_ns = wall_clock_ns() - made_before_ns_;
        d.beam_enable = true;
        d.hold_reasons = 0;
        d.qualified_since_seq = 0;
        writer_->write(d);
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    });
  }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

 private:
  ipc::Participant participant_;
  std::string room_;
  ipc::QosPtr qos_;
  std::unique_ptr<ipc::Writer<respgate_v1_GatingDecision>> writer_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::uint64_t seq_ = 0;
  std::int64_t made_before_ns_ = 0;

  static std::int64_t wall_clock_ns() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }
};

std::string daemon_config(const std::string& room) {
  const std::string path = test::temp_path(room + ".toml");
  // A window wide enough that the beam stays on once the gate tracks; one regular cycle
  // qualifies.
  // (beyond the clinical limits: the test widens them).
  test::write_file(path, "[daemon]\nroom_id = \"" + room +
                             "\"\n[sim]\nrate_bpm = 15.0\n"
                             "[limits]\nwindow_max_mm = 50.0\nwindow_max_width_mm = 60.0\n"
                             "[gate]\nwindow_lower = -5.0\nwindow_upper = 50.0\n"
                             "required_regular_cycles = 1\noutlier_share = 3.0\nmax_amplitude_deviation = 1.0\n"
                             "max_period_deviation = 1.0\narm_at_start = true\n");
  return path;
}

bool wait_for_permit(const test::ChildProcess& linac, bool on, std::chrono::seconds timeout) {
  const std::int64_t end = test::now_ns() + std::chrono::nanoseconds(timeout).count();
  while (test::now_ns() < end) {
    const auto t = test::permit_transitions(linac.log());
    if (!t.empty() && t.back().on == on) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// ON, and ON without a break for `steady` (on a loaded host a late decision can turn it off and
// re-qualification then takes a breathing cycle: wait for the next steady stretch).
bool wait_for_steady_on(const test::ChildProcess& linac, std::chrono::seconds timeout,
                        std::chrono::milliseconds steady = std::chrono::milliseconds(500)) {
  const std::int64_t end = test::now_ns() + std::chrono::nanoseconds(timeout).count();
  while (test::now_ns() < end) {
    const auto t = test::permit_transitions(linac.log());
    if (!t.empty() && t.back().on && test::now_ns() - t.back().mono_ns >= std::chrono::nanoseconds(steady).count())
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

const test::PermitTransition* first_after(const std::vector<test::PermitTransition>& t, std::int64_t from_ns, bool on) {
  for (const auto& tr : t)
    if (tr.mono_ns >= from_ns && tr.on == on) return &tr;
  return nullptr;
}

int domain_for(int salt) { return 100 + static_cast<int>((getpid() + salt) % 100); }

}  // namespace

TEST_CASE(
    "respgate-linac: a frozen daemon beside another room's writer drops the permit; it returns after "
    "re-qualification") {
  const int domain = domain_for(67);
  const std::string env = "RESPGATE_DDS_DOMAIN=" + std::to_string(domain);
  FakeWriter other_room(domain, "trust-other");
  other_room.start();
  test::ChildProcess linac({linac_path(), "--room", "trust", "--deadline-ms", "300"}, {env},
                           test::temp_path("trust-linac.log"));
  test::ChildProcess daemon({test::respgated_path(), "--config", daemon_config("trust")}, {env},
                            test::temp_path("trust-daemon.log"));
  REQUIRE(linac.started());
  REQUIRE(daemon.started());
  INFO("linac log:\n" << linac.log() << "\ndaemon log:\n" << daemon.log());
  REQUIRE(wait_for_steady_on(linac, std::chrono::seconds(90)));

  const std::int64_t stopped_ns = test::now_ns();
  daemon.signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::int64_t continued_ns = test::now_ns();
  daemon.signal(SIGCONT);
  const bool back = wait_for_permit(linac, true, std::chrono::seconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  linac.signal(SIGTERM);
  CHECK(linac.wait_exit(std::chrono::seconds(5)) == 0);
  daemon.signal(SIGTERM);
  daemon.wait_exit(std::chrono::seconds(10));
  other_room.stop();

  const auto t = test::permit_transitions(linac.log());
  const auto* off = first_after(t, stopped_ns, false);
  REQUIRE(off != nullptr);
  const double off_after_ms = static_cast<double>(off->mono_ns - stopped_ns) * 1e-6;
  INFO("permit OFF " << off_after_ms << " ms after SIGSTOP: " << off->line);
  // The room's own writer was seen lost, not only its decisions stale: another writer on the
  // domain did not mask its liveliness.
  CHECK(off->line.find("liveliness") != std::string::npos);
  CHECK(off_after_ms <= kLongestDeadlineMs + 50.0);  // the deadline plus the client's poll and scheduling
  const auto* on = first_after(t, stopped_ns, true);
  REQUIRE(back);
  REQUIRE(on != nullptr);
  const double on_after_cont_s = static_cast<double>(on->mono_ns - continued_ns) * 1e-9;
  INFO("permit ON again " << on_after_cont_s << " s after SIGCONT: " << on->line);
  // Not on a gate state that has not seen the patient: a complete cycle after the stall first.
  CHECK(on_after_cont_s >= kBreathingPeriodS);
  CHECK(daemon.log().find("requalifying") != std::string::npos);
  std::printf(
      "linac: permit OFF %.1f ms after SIGSTOP of respgated (liveliness; deadline %.0f ms, another room's "
      "writer on the domain); ON again %.2f s after SIGCONT (breathing period %.0f s)\n",
      off_after_ms, kLongestDeadlineMs, on_after_cont_s, kBreathingPeriodS);
}

TEST_CASE("respgate-linac: a second writer for the room holds (conflict) and never masks a frozen daemon") {
  const int domain = domain_for(71);
  const std::string env = "RESPGATE_DDS_DOMAIN=" + std::to_string(domain);
  FakeWriter same_room(domain, "trust2");
  test::ChildProcess linac({linac_path(), "--room", "trust2", "--deadline-ms", "150"}, {env},
                           test::temp_path("trust2-linac.log"));
  test::ChildProcess daemon({test::respgated_path(), "--config", daemon_config("trust2")}, {env},
                            test::temp_path("trust2-daemon.log"));
  REQUIRE(linac.started());
  REQUIRE(daemon.started());
  INFO("linac log:\n" << linac.log() << "\ndaemon log:\n" << daemon.log());
  REQUIRE(wait_for_steady_on(linac, std::chrono::seconds(90)));

  // A second writer speaks for the room: off (conflict) at its first decision.
  const std::int64_t fake_ns = test::now_ns();
  same_room.start();
  REQUIRE(wait_for_permit(linac, false, std::chrono::seconds(5)));
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto during = test::permit_transitions(linac.log());
  CHECK(during.back().line.find("two respgated writers") != std::string::npos);
  CHECK(first_after(during, fake_ns, true) == nullptr);

  // The daemon freezes while the second writer goes on: the permit stays off for good.
  const std::int64_t stopped_ns = test::now_ns();
  daemon.signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  linac.signal(SIGTERM);
  CHECK(linac.wait_exit(std::chrono::seconds(5)) == 0);
  same_room.stop();
  daemon.signal(SIGKILL);
  daemon.wait_exit(std::chrono::seconds(5));
  CHECK(first_after(test::permit_transitions(linac.log()), fake_ns, true) == nullptr);
  CHECK(stopped_ns > fake_ns);
}

namespace {

// The count N in respgate-linac's closing line "... N <what>".
long long closing_count(const std::string& log, const std::string& what) {
  const auto at = log.find(" " + what);
  if (at == std::string::npos) return -1;
  const auto from = log.rfind(' ', at - 1) + 1;
  return std::stoll(log.substr(from, at - from));
}

// respgate-linac for `room` beside a FakeWriter of that room for `seconds`, with a decision
// log; returns its output (after a clean SIGTERM exit).
struct FakeWriterRun {
  std::string log;
  std::string decision_log;
};
FakeWriterRun run_linac_beside_fake_writer(const std::string& room, int salt, std::int64_t made_before_ms,
                                           std::chrono::seconds seconds) {
  const int domain = domain_for(salt);
  const std::string env = "RESPGATE_DDS_DOMAIN=" + std::to_string(domain);
  const std::string decision_log = test::temp_path(room + "-decisions.txt");
  std::remove(decision_log.c_str());
  FakeWriter fake(domain, room, made_before_ms);
  test::ChildProcess linac({linac_path(), "--room", room, "--deadline-ms", "150", "--decision-log", decision_log},
                           {env}, test::temp_path(room + "-linac.log"));
  REQUIRE(linac.started());
  fake.start();
  std::this_thread::sleep_for(seconds);
  fake.stop();
  linac.signal(SIGTERM);
  CHECK(linac.wait_exit(std::chrono::seconds(5)) == 0);
  return {linac.log(), test::read_file(decision_log)};
}

// The decision log's entries (its lines but the comments) with `accepted` 1 and 0.
std::pair<long long, long long> logged_accepted_refused(const std::string& decision_log) {
  long long accepted = 0, refused = 0;
  std::istringstream lines(decision_log);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#') continue;
    (line.back() == '1' ? accepted : refused) += 1;
  }
  return {accepted, refused};
}

}  // namespace

TEST_CASE("respgate-linac: a writer that is no daemon never turns the permit on") {
  const FakeWriterRun run = run_linac_beside_fake_writer("trust3", 73, 0, std::chrono::seconds(5));
  INFO(run.log);
  CHECK(run.log.find("permit=ON") == std::string::npos);
  // It did hear the writer (its decisions accepted, as no other writer spoke), and held; its
  // decision log has every one of them.
  const long long accepted = closing_count(run.log, "decisions accepted");
  CHECK(accepted > 20);
  CHECK(logged_accepted_refused(run.decision_log) == std::pair<long long, long long>{accepted, 0});
}

TEST_CASE("respgate-linac: decisions made longer ago than the deadline are refused, as delayed") {
  // a 200 ms delay on the way, or a clock 200 ms behind
  const FakeWriterRun run = run_linac_beside_fake_writer("trust4", 79, 200, std::chrono::seconds(3));
  INFO(run.log);
  CHECK(run.log.find("permit=ON") == std::string::npos);
  CHECK(closing_count(run.log, "decisions accepted") == 0);
  const long long delayed = closing_count(run.log, "of them delayed");
  CHECK(delayed > 20);
  CHECK(logged_accepted_refused(run.decision_log) == std::pair<long long, long long>{0, delayed});
}

namespace {
int run_shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
// Runs a tool with bad arguments: it must fail before doing anything, naming the problem.
std::string refused(const std::string& command) {
  const std::string out = test::temp_path("refused.out");
  const int rc = run_shell(command + " >" + out + " 2>&1");
  const std::string text = test::read_file(out);
  INFO(command << " -> " << rc << ": " << text);
  CHECK(rc != 0);
  return text;
}
}  // namespace

TEST_CASE("every tool refuses NaN and infinities, and respgate-linac a deadline above 300 ms") {
  const std::string linac = linac_path(), daemon = test::respgated_path(), ctl = test::respgatectl_path();
  const std::string calibrate = test::binary_dir() + "/daemon/respgate-calibrate/respgate-calibrate";
  CHECK(refused(linac + " --deadline-ms nan").find("finite") != std::string::npos);
  CHECK(refused(linac + " --deadline-ms inf").find("finite") != std::string::npos);
  CHECK(refused(linac + " --deadline-ms 301").find("at most 300 ms") != std::string::npos);
  CHECK(refused(linac + " --deadline-ms 0").find("greater than 0") != std::string::npos);
  CHECK(refused(linac + " --duration nan").find("finite") != std::string::npos);
  CHECK(refused(daemon + " --duration nan").find("finite") != std::string::npos);
  CHECK(refused(daemon + " --duration inf").find("finite") != std::string::npos);
  CHECK(refused(daemon + " --duration -inf").find("finite") != std::string::npos);
  CHECK(refused(ctl + " monitor --duration nan").find("finite") != std::string::npos);
  CHECK(refused(ctl + " status --timeout inf").find("finite") != std::string::npos);
  CHECK(refused(ctl + " arm --timeout nan").find("finite") != std::string::npos);
  CHECK(refused(ctl + " set-window nan 1").find("finite") != std::string::npos);
  CHECK(refused(ctl + " set-phase-window 0.2 inf").find("finite") != std::string::npos);
  CHECK(refused(calibrate + " --simulate -o /dev/null --noise-mm nan").find("finite") != std::string::npos);
  CHECK(refused(calibrate + " --simulate -o /dev/null --distances-mm 1000 nan").find("finite") != std::string::npos);
}
