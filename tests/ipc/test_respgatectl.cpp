// respgatectl end to end against in-test publishers (loopback, own domain per case). The
// child process inherits CYCLONEDDS_URI, discovery tag included, so it sees only this test.
#include "dds_test_env.hpp"
#include "samples.hpp"

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/writer.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <sstream>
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

// Its stdout only: the answer, without the lines on stderr.
std::string ctl_stdout(dds_domainid_t domain, const std::string& args) {
  return std::string(RESPGATECTL_PATH) + " --domain " + std::to_string(domain) + " " + args + " 2>/dev/null";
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

  // --json: one object, the same fields under the names of docs/tools.md.
  const CommandResult json = run_command(ctl_stdout(kDomainCtlStatus, "--room room7 status --timeout 5 --json"));
  CHECK(json.exit_code == 0);
  const nlohmann::json j = nlohmann::json::parse(json.output);
  CHECK(j.at("room_id") == "room7");
  CHECK(j.at("state") == "running");
  CHECK(j.at("source") == "sim: phantom 200x200 @ 20 Hz");
  CHECK(j.at("frames_dropped") == 3);
  CHECK(j.at("hold_reasons") == nlohmann::json::array({"not_armed"}));
  CHECK(j.at("hold_reasons_mask") == respgate_v1_HOLD_NOT_ARMED);
  CHECK(j.at("capture_to_publish_p99_us") == 1234.0);
  CHECK(j.at("wire_version") == respgate_v1_WIRE_VERSION);

  const CommandResult none = run_command(ctl(kDomainCtlStatus, "--room room8 status --timeout 0.5"));
  CHECK(none.exit_code == 2);
  CHECK(none.output.find("no respgated answered for room room8 within 0.5 s") != std::string::npos);
}

TEST_CASE("respgatectl monitor shows live decisions and exits 0, or 2 without", "[ctl][dds]") {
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
  const CommandResult json =
      run_command(ctl_stdout(kDomainCtlMonitor, "--room room7 monitor --json --duration 1.5 --interval-ms 250"));
  stop = true;
  publisher.join();

  CHECK(seen.exit_code == 0);
  CHECK(seen.output.find("room room7 HOLD: not_armed|out_of_window") != std::string::npos);
  CHECK(seen.output.find("abdomen/displacement_mm") != std::string::npos);
  CHECK(seen.output.find("\x1b[") == std::string::npos);  // no ANSI into a pipe
  CHECK(unseen.exit_code == 2);
  CHECK(unseen.output.find("no daemon seen for room room8") != std::string::npos);
  // A participant of room8 lives in partition respgate.room8: room7's decisions never reach it.
  CHECK(unseen.output.find("room7") == std::string::npos);

  // --json: every line one object, written per interval.
  CHECK(json.exit_code == 0);
  std::istringstream lines(json.output);
  int objects = 0, decisions = 0;
  for (std::string line; std::getline(lines, line);) {
    const nlohmann::json j = nlohmann::json::parse(line);
    ++objects;
    CHECK(j.at("room_id") == "room7");
    if (j.at("decision").is_null()) continue;
    ++decisions;
    const nlohmann::json& d = j.at("decision");
    CHECK(d.at("beam_on") == false);
    CHECK(d.at("gate") == "HOLD: not_armed|out_of_window");
    CHECK(d.at("hold_reasons") == nlohmann::json::array({"not_armed", "out_of_window"}));
    CHECK(d.at("gating_region") == "abdomen");
    CHECK(d.at("gating_quantity") == "displacement_mm");
    CHECK(d.at("decision_seq").get<std::uint64_t>() > 0);
  }
  CHECK(objects >= 4);  // 1.5 s at 250 ms
  CHECK(decisions >= 3);
}
