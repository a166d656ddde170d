// respgatectl end to end against in-test publishers (loopback, own domain per case). The
// child process inherits CYCLONEDDS_URI, discovery tag included, so it sees only this test.
#include "dds_test_env.hpp"
#include "samples.hpp"

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/writer.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include <time.h>

using namespace respgate::ipc;
using namespace respgate::ipc::test;
using namespace std::chrono_literals;

namespace {

std::string ctl(dds_domainid_t domain, const std::string& args) {
  return std::string(RESPGATECTL_PATH) + " --domain " + std::to_string(domain) + " " + args + " 2>&1";
}

int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

TEST_CASE("respgatectl status prints the room's newest status", "[ctl][dds]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room7"), kDomainCtlStatus);
  Writer<respgate_v1_DaemonStatus> writer(pub, qos::status_writer().get());
  respgate_v1_DaemonStatus s{};
  copy_bounded(s.room_id, "room7");
  s.wire_version = respgate_v1_WIRE_VERSION;
  copy_bounded(s.state, "running");
  copy_bounded(s.source, "sim: phantom 200x200 @ 20 Hz");
  s.frames_dropped = 3;
  s.hold_reasons = respgate_v1_HOLD_NOT_ARMED;
  s.capture_to_publish_p99_us = 1234.0f;
  writer.write(s);

  const CommandResult ok = run_command(ctl(kDomainCtlStatus, "--room room7 status --timeout 5"));
  CHECK(ok.exit_code == 0);
  CHECK(ok.output.find("room7") != std::string::npos);
  CHECK(ok.output.find("running") != std::string::npos);
  CHECK(ok.output.find("not_armed") != std::string::npos);
  CHECK(ok.output.find("frames dropped       3") != std::string::npos);
  CHECK(ok.output.find("capture->publish p99 1234 us") != std::string::npos);

  const CommandResult none = run_command(ctl(kDomainCtlStatus, "--room room8 status --timeout 0.5"));
  CHECK(none.exit_code == 1);
  CHECK(none.output.find("no respgated answered for room room8 within 0.5 s") != std::string::npos);
}

TEST_CASE("respgatectl monitor shows live decisions and exits 0, or 1 without", "[ctl][dds]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room7"), kDomainCtlMonitor);
  Writer<respgate_v1_GatingDecision> writer(pub, qos::decision_writer(50ms).get());
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    for (uint64_t seq = 1; !stop; ++seq) {
      respgate_v1_GatingDecision d = make_decision("room7", seq);
      d.capture_ns = clock_ns(CLOCK_MONOTONIC);
      d.decision_ns = d.capture_ns;
      d.decision_utc_ns = clock_ns(CLOCK_REALTIME);
      writer.write(d);
      std::this_thread::sleep_for(50ms);
    }
  });
  // Not a terminal (a pipe): one plain line per interval.
  const CommandResult seen =
      run_command(ctl(kDomainCtlMonitor, "--room room7 monitor --duration 1.5 --interval-ms 250"));
  const CommandResult unseen =
      run_command(ctl(kDomainCtlMonitor, "--room room8 monitor --duration 0.6 --interval-ms 250"));
  stop = true;
  publisher.join();

  CHECK(seen.exit_code == 0);
  CHECK(seen.output.find("room room7 HOLD: not_armed|out_of_window") != std::string::npos);
  CHECK(seen.output.find("abdomen/displacement_mm") != std::string::npos);
  CHECK(seen.output.find("\x1b[") == std::string::npos);  // no ANSI into a pipe
  CHECK(unseen.exit_code == 1);
  CHECK(unseen.output.find("no daemon seen for room room8") != std::string::npos);
  // A participant of room8 lives in partition respgate.room8: room7's decisions never reach it.
  CHECK(unseen.output.find("room7") == std::string::npos);
}
