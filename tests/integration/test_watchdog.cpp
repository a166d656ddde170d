// systemd integration and the watchdog, against the real respgated:
//   - READY=1 once decisions flow, WATCHDOG=1 pings while every thread beats;
//   - a real-time thread that stops beating (the camera driver hangs inside a call) forces
//     HOLD (watchdog) on the decision topic and stops the pings; both recover after it;
//   - every other thread (commands, couch re-check, recorder, publisher, processing), stopped
//     on its own from outside (ptrace), stops the pings after its heartbeat timeout and, but
//     for the publisher, holds the beam (watchdog); the pings resume once it runs again;
//   - STOPPING=1 on SIGTERM.
// systemd is played by a datagram socket of this test (NOTIFY_SOCKET, WATCHDOG_USEC).
#include <catch2/catch.hpp>

#include <dirent.h>
#include <sys/ptrace.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "notify_socket.hpp"

using namespace respgate;

namespace {

using test::Notification;
using test::NotifySocket;
using test::now_ns;

// The thread of process pid named name (its comm), or -1.
pid_t find_thread(pid_t pid, const std::string& name) {
  const std::string dir = "/proc/" + std::to_string(pid) + "/task";
  DIR* d = opendir(dir.c_str());
  if (!d) return -1;
  pid_t found = -1;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    std::string comm = test::read_file(dir + "/" + e->d_name + "/comm");
    while (!comm.empty() && comm.back() == '\n') comm.pop_back();
    if (comm == name) found = static_cast<pid_t>(std::atoi(e->d_name));
  }
  closedir(d);
  return found;
}

// Stops one thread of another process, only that one (the rest run on), until destroyed:
// ptrace seizes and interrupts it, as a thread stuck in a call would stand still.
class ThreadStop {
 public:
  explicit ThreadStop(pid_t tid) : tid_(tid) {
    if (ptrace(PTRACE_SEIZE, tid_, nullptr, nullptr) != 0) {
      error_ = std::string("PTRACE_SEIZE: ") + std::strerror(errno);
      return;
    }
    seized_ = true;
    if (ptrace(PTRACE_INTERRUPT, tid_, nullptr, nullptr) != 0) {
      error_ = std::string("PTRACE_INTERRUPT: ") + std::strerror(errno);
      return;
    }
    int status = 0;
    stopped_ = waitpid(tid_, &status, __WALL) == tid_ && WIFSTOPPED(status);
    if (!stopped_) error_ = "the thread did not stop";
  }
  ~ThreadStop() {
    if (seized_) ptrace(PTRACE_DETACH, tid_, nullptr, nullptr);
  }
  ThreadStop(const ThreadStop&) = delete;
  ThreadStop& operator=(const ThreadStop&) = delete;
  [[nodiscard]] bool stopped() const { return stopped_; }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  pid_t tid_;
  bool seized_ = false, stopped_ = false;
  std::string error_;
};

}  // namespace

TEST_CASE("respgated: READY, watchdog pings only while healthy, HOLD when a real-time thread hangs") {
  constexpr double kHangAfterS = 8.0, kHangS = 3.0;
  const int domain = 100 + static_cast<int>((getpid() + 37) % 100);
  const std::string config = test::temp_path("watchdog.toml");
  test::write_file(config, "[daemon]\nroom_id = \"wd\"\n[sim]\nhang_after_s = 8.0\nhang_duration_s = 3.0\n");
  NotifySocket notify(test::temp_path("notify.sock"));
  REQUIRE(notify.ok());

  ipc::Participant participant(ipc::Partition::room("wd"), static_cast<dds_domainid_t>(domain));
  const auto qos = ipc::qos::decision_reader(std::chrono::milliseconds(50));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());

  test::ChildProcess daemon({test::respgated_path(), "--config", config, "--arm-at-start"},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain),
                             "NOTIFY_SOCKET=" + test::temp_path("notify.sock"), "WATCHDOG_USEC=400000"},
                            test::temp_path("watchdog.log"));
  REQUIRE(daemon.started());

  std::vector<Notification> notes;
  std::int64_t first_watchdog_hold_ns = 0, last_watchdog_hold_ns = 0, frames_back_ns = 0;
  std::uint64_t last_frame_before_hang = 0;
  const std::int64_t start = now_ns();
  while (now_ns() - start < static_cast<std::int64_t>((kHangAfterS + kHangS + 5.0) * 1e9)) {
    decisions.take_each(std::chrono::milliseconds(20),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                          if (d.hold_reasons & kHoldWatchdog) {
                            CHECK_FALSE(d.beam_enable);
                            if (!first_watchdog_hold_ns) first_watchdog_hold_ns = now_ns();
                            last_watchdog_hold_ns = now_ns();
                          } else if (!(d.hold_reasons & kHoldNoFreshFrame)) {
                            if (!first_watchdog_hold_ns) last_frame_before_hang = d.frame_seq;
                            if (first_watchdog_hold_ns && !frames_back_ns && d.frame_seq > last_frame_before_hang)
                              frames_back_ns = now_ns();
                          }
                        });
    notify.drain(notes);
  }
  daemon.signal(SIGTERM);
  const int exit_code = daemon.wait_exit(std::chrono::seconds(10));
  notify.drain(notes);
  INFO("daemon log:\n" << daemon.log());
  CHECK(exit_code == 0);

  std::int64_t ready_ns = 0;
  std::vector<std::int64_t> pings;
  bool stopping = false;
  for (const auto& n : notes) {
    if (n.text.find("READY=1") != std::string::npos && !ready_ns) ready_ns = n.at_ns;
    if (n.text.find("WATCHDOG=1") != std::string::npos) pings.push_back(n.at_ns);
    if (n.text.find("STOPPING=1") != std::string::npos) stopping = true;
  }
  CHECK(ready_ns != 0);
  CHECK(stopping);
  REQUIRE(first_watchdog_hold_ns != 0);
  REQUIRE(pings.size() > 5);

  // Pings before the hang, none while the thread hangs (after the heartbeat timeout), pings again after.
  const std::int64_t hang_start = first_watchdog_hold_ns;
  int before = 0, during = 0, after = 0;
  for (const std::int64_t p : pings) {
    if (p < hang_start - 600'000'000)
      ++before;
    else if (p > hang_start + 100'000'000 && p < last_watchdog_hold_ns)
      ++during;
    else if (p > last_watchdog_hold_ns + 200'000'000)
      ++after;
  }
  INFO(pings.size() << " pings: " << before << " before the hang, " << during << " during, " << after << " after");
  CHECK(before >= 5);
  CHECK(during == 0);
  CHECK(after >= 2);
  CHECK(frames_back_ns > last_watchdog_hold_ns - 200'000'000);  // frames resumed after the hang
  const double hold_span_s = static_cast<double>(last_watchdog_hold_ns - first_watchdog_hold_ns) * 1e-9;
  INFO("watchdog HOLD published for " << hold_span_s << " s of a " << kHangS << " s hang");
  CHECK(hold_span_s > 1.5);
}

TEST_CASE("respgated: the watchdog is fed only while every thread beats; a stuck thread holds and stops the pings") {
  const int domain = 100 + static_cast<int>((getpid() + 53) % 100);
  const std::string config = test::temp_path("watchdog-threads.toml");
  test::write_file(
      config, "[daemon]\nroom_id = \"wdt\"\n[recording]\ndirectory = \"" + test::temp_path("wdt-sessions") + "\"\n");
  NotifySocket notify(test::temp_path("notify-threads.sock"));
  REQUIRE(notify.ok());

  ipc::Participant participant(ipc::Partition::room("wdt"), static_cast<dds_domainid_t>(domain));
  const auto qos = ipc::qos::decision_reader(std::chrono::milliseconds(50));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());
  test::ChildProcess daemon(
      {test::respgated_path(), "--config", config, "--arm-at-start"},
      {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain), "NOTIFY_SOCKET=" + notify.path(), "WATCHDOG_USEC=400000"},
      test::temp_path("watchdog-threads.log"));
  REQUIRE(daemon.started());

  std::vector<Notification> notes;
  std::vector<std::pair<std::int64_t, HoldMask>> holds;  // (received, hold_reasons) per decision
  const auto pump = [&](std::int64_t until_ns) {
    while (now_ns() < until_ns) {
      decisions.take_each(std::chrono::milliseconds(20),
                          [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                            holds.emplace_back(now_ns(), d.hold_reasons);
                          });
      notify.drain(notes);
    }
  };
  pump(now_ns() + 4'000'000'000);  // started, pinging

  struct Stall {
    const char* thread;  // its name (comm)
    double timeout_s;    // its heartbeat timeout (supervision.hpp, at 20 Hz)
    bool holds;          // the beam is held while it is stuck (the publisher cannot publish)
    std::int64_t stop_ns = 0, resume_ns = 0;
  };
  std::vector<Stall> stalls = {{"rg-command", 3.0, true},
                               {"rg-couch", 5.0, true},
                               {"rg-record", 10.0, true},
                               {"rg-publish", 1.0, false},
                               {"rg-process", 0.5, true}};
  std::string ptrace_error;
  for (Stall& st : stalls) {
    const pid_t tid = find_thread(daemon.pid(), st.thread);
    INFO("thread " << st.thread);
    REQUIRE(tid > 0);
    {
      ThreadStop stop(tid);
      if (!stop.stopped()) {
        ptrace_error = stop.error();
        break;
      }
      st.stop_ns = now_ns();
      pump(st.stop_ns + static_cast<std::int64_t>((st.timeout_s + 1.5) * 1e9));
      st.resume_ns = now_ns();
    }
    pump(st.resume_ns + 2'500'000'000);
  }
  daemon.signal(SIGTERM);
  const int exit_code = daemon.wait_exit(std::chrono::seconds(10));
  notify.drain(notes);
  INFO("daemon log:\n" << daemon.log());
  CHECK(exit_code == 0);
  if (!ptrace_error.empty()) {
    WARN("cannot stop a single thread here (" << ptrace_error << "): the per-thread stalls were not tested");
    return;
  }
  const std::vector<std::int64_t> pings = test::watchdog_pings(notes);
  for (const Stall& st : stalls) {
    const auto timeout_ns = static_cast<std::int64_t>(st.timeout_s * 1e9);
    const int before = test::pings_between(pings, st.stop_ns - 1'500'000'000, st.stop_ns);
    // After the timeout the main thread stops pinging within its 50 ms loop: 300 ms of margin.
    const int during = test::pings_between(pings, st.stop_ns + timeout_ns + 300'000'000, st.resume_ns);
    const int after = test::pings_between(pings, st.resume_ns + 500'000'000, st.resume_ns + 2'500'000'000);
    bool watchdog_hold = false;
    for (const auto& [at, reasons] : holds)
      if (at > st.stop_ns + timeout_ns && at < st.resume_ns + 300'000'000 && (reasons & kHoldWatchdog))
        watchdog_hold = true;
    INFO(st.thread << " stuck for " << (st.resume_ns - st.stop_ns) / 1'000'000 << " ms: pings " << before << " before, "
                   << during << " while stuck past its timeout, " << after << " after; watchdog hold "
                   << (watchdog_hold ? "seen" : "not seen"));
    CHECK(before >= 4);
    CHECK(during == 0);
    CHECK(after >= 4);
    if (st.holds) CHECK(watchdog_hold);
  }
}
