// systemd integration and the watchdog, against the real respgated:
//   - READY=1 once decisions flow, WATCHDOG=1 pings while the data path is healthy;
//   - a real-time thread that stops beating (the camera driver hangs inside a call) forces
//     HOLD (watchdog) on the decision topic and stops the pings; both recover after it;
//   - STOPPING=1 on SIGTERM.
// systemd is played by a datagram socket of this test (NOTIFY_SOCKET, WATCHDOG_USEC).
#include <catch2/catch.hpp>

#include <sys/socket.h>
#include <sys/un.h>

#include <vector>

#include "core/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"

using namespace respgate;

namespace {

using test::now_ns;

struct Notification {
  std::string text;
  std::int64_t at_ns;
};

class NotifySocket {
 public:
  explicit NotifySocket(std::string path) : path_(std::move(path)) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path_.c_str());
    unlink(path_.c_str());
    ok_ = fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  [[nodiscard]] bool ok() const { return ok_; }
  void drain(std::vector<Notification>& out) {
    char buf[512];
    for (;;) {
      const ssize_t n = recv(fd_, buf, sizeof buf - 1, 0);
      if (n <= 0) return;
      out.push_back({std::string(buf, static_cast<std::size_t>(n)), now_ns()});
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool ok_ = false;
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
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain), "NOTIFY_SOCKET=" + test::temp_path("notify.sock"),
                             "WATCHDOG_USEC=400000"},
                            test::temp_path("watchdog.log"));
  REQUIRE(daemon.started());

  std::vector<Notification> notes;
  std::int64_t first_watchdog_hold_ns = 0, last_watchdog_hold_ns = 0, frames_back_ns = 0;
  std::uint64_t last_frame_before_hang = 0;
  const std::int64_t start = now_ns();
  while (now_ns() - start < static_cast<std::int64_t>((kHangAfterS + kHangS + 5.0) * 1e9)) {
    decisions.take_each(std::chrono::milliseconds(20), [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
      if (d.hold_reasons & kHoldWatchdog) {
        CHECK_FALSE(d.beam_enable);
        if (!first_watchdog_hold_ns) first_watchdog_hold_ns = now_ns();
        last_watchdog_hold_ns = now_ns();
      } else if (!(d.hold_reasons & kHoldNoFreshFrame)) {
        if (!first_watchdog_hold_ns) last_frame_before_hang = d.frame_seq;
        if (first_watchdog_hold_ns && !frames_back_ns && d.frame_seq > last_frame_before_hang) frames_back_ns = now_ns();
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
    if (p < hang_start - 600'000'000) ++before;
    else if (p > hang_start + 100'000'000 && p < last_watchdog_hold_ns) ++during;
    else if (p > last_watchdog_hold_ns + 200'000'000) ++after;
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
