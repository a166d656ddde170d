// DDS Security enforced by DDS itself, with a fresh site PKI (scripts/site-pki.sh): real
// respgated, respgate-linac and respgatectl processes, and respgate-sec-probe for the actions
// no respgate tool would try. Each forbidden action fails at the DDS level: the writer is
// refused (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY, probe exit 3) or never matched (exit 4) while
// a permitted twin, run at the same time, does match (exit 0).
#include "security_site.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

using namespace respgate::test;
using namespace std::chrono_literals;

namespace {

constexpr int kMatched = 0, kRefused = 3, kUnmatched = 4, kNoParticipant = 5;
// Negative probes wait this long; a permitted twin matches in about a second (the handshake
// takes ~0.3 s per pair on loopback).
constexpr const char* kWaitMs = "3000";

std::string probe_path() { return binary_dir() + "/tests/security/respgate-sec-probe"; }
std::string linac_path() { return binary_dir() + "/daemon/respgate-linac/respgate-linac"; }

struct Result {
  int exit_code;
  std::string output;
};

// A child process under one identity (security.xml path, "" unsecured).
class Run {
 public:
  Run(const std::string& xml, std::vector<std::string> argv, const std::string& name)
      : child_(std::make_unique<ChildProcess>(argv, site().env(xml), temp_path(name + ".log"))) {
    REQUIRE(child_->started());
  }
  Result finish(std::chrono::milliseconds timeout = 20s) {
    const int rc = child_->wait_exit(timeout);
    Result r{rc, child_->log()};
    UNSCOPED_INFO("--- " << r.output << "--- exit " << rc);
    return r;
  }
  ChildProcess& process() { return *child_; }

 private:
  std::unique_ptr<ChildProcess> child_;
};

Run probe(const std::string& xml, const std::string& name, std::vector<std::string> args) {
  args.insert(args.begin(), probe_path());
  return Run(xml, args, name);
}

bool wait_for_log(ChildProcess& p, const std::string& text, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (p.log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

// respgated of room1 under --require-security, secured as daemon-room1, once per test run.
ChildProcess& secured_daemon() {
  static std::unique_ptr<ChildProcess> daemon = [] {
    auto d =
        std::make_unique<ChildProcess>(std::vector<std::string>{respgated_path(), "--require-security"},
                                       site().env(site().security_xml("daemon-room1")), temp_path("daemon-room1.log"));
    return d;
  }();
  REQUIRE(daemon->started());
  const bool ready = wait_for_log(*daemon, "ready: ", 60s);
  INFO(daemon->log());
  REQUIRE(ready);
  return *daemon;
}

}  // namespace

TEST_CASE("secured room1 end to end: daemon, LINAC, console and monitor", "[security][dds]") {
  ChildProcess& daemon = secured_daemon();
  CHECK(daemon.log().find("DDS: secured (DDS Security) as CN=daemon-room1,O=respgate, partition respgate.room1") !=
        std::string::npos);

  Run linac(site().security_xml("linac-room1"),
            {linac_path(), "--room", "room1", "--require-security", "--duration", "3"}, "linac-room1");
  Run linac_reader = probe(site().security_xml("linac-room1"), "linac-reader",
                           {"reader", "decision", "--room", "room1", "--wait-ms", kWaitMs});
  Run monitor =
      probe(site().security_xml("monitor"), "monitor", {"reader", "status", "--all-rooms", "--wait-ms", "4000"});
  Run room2_status = probe(site().security_xml("daemon-room2"), "daemon-room2-status",
                           {"writer", "status", "--room", "room2", "--wait-ms", "4000"});
  Run disarm(site().security_xml("console-room1"), {respgatectl_path(), "--room", "room1", "disarm", "--timeout", "15"},
             "console-disarm");
  Run status(site().security_xml("console-room1"), {respgatectl_path(), "--room", "room1", "status", "--timeout", "15"},
             "console-status");

  const Result l = linac.finish();
  CHECK(l.exit_code == 0);
  CHECK(l.output.find("DDS: secured (DDS Security) as CN=linac-room1,O=respgate") != std::string::npos);
  const Result lr = linac_reader.finish();
  CHECK(lr.exit_code == kMatched);  // the LINAC identity receives room1's decisions
  const Result d = disarm.finish();
  CHECK(d.exit_code == 0);  // the command was acked
  CHECK(d.output.find("accepted") != std::string::npos);
  CHECK(d.output.find("secured (DDS Security) as CN=console-room1,O=respgate") != std::string::npos);
  const Result s = status.finish();
  CHECK(s.exit_code == 0);
  CHECK(s.output.find("DDS Security         yes") != std::string::npos);
  const Result m = monitor.finish();
  CHECK(m.exit_code == kMatched);
  CHECK(m.output.find("rooms=room1,room2") != std::string::npos);  // every room, through the wildcard
  CHECK(room2_status.finish().exit_code == kMatched);
}

TEST_CASE("an unauthenticated participant's command or decision is never matched", "[security][dds]") {
  secured_daemon();
  Run command = probe("", "unsecured-command", {"writer", "command", "--room", "room1", "--wait-ms", kWaitMs});
  Run decision = probe("", "unsecured-decision", {"writer", "decision", "--room", "room1", "--wait-ms", kWaitMs});
  // The LINAC's reader meanwhile: it matches the daemon's writer, and that one only.
  Run linac = probe(site().security_xml("linac-room1"), "linac-reader-2",
                    {"reader", "decision", "--room", "room1", "--wait-ms", kWaitMs});
  Run twin = probe(site().security_xml("console-room1"), "console-twin",
                   {"writer", "command", "--room", "room1", "--wait-ms", "1500"});
  CHECK(command.finish().exit_code == kUnmatched);
  CHECK(decision.finish().exit_code == kUnmatched);
  const Result l = linac.finish();
  CHECK(l.exit_code == kMatched);
  CHECK(l.output.find("matched_max=1") != std::string::npos);
  CHECK(twin.finish().exit_code == kMatched);
}

TEST_CASE("the monitor and the LINAC cannot publish a command or a disarm", "[security][dds]") {
  Run command = probe(site().security_xml("monitor"), "monitor-command",
                      {"writer", "command", "--room", "room1", "--wait-ms", "0"});
  Run disarm = probe(site().security_xml("monitor"), "monitor-disarm",
                     {"writer", "disarm", "--room", "room1", "--wait-ms", "0"});
  Run linac_disarm = probe(site().security_xml("linac-room1"), "linac-disarm",
                           {"writer", "disarm", "--room", "room1", "--wait-ms", "0"});
  for (Run* run : {&command, &disarm, &linac_disarm}) {
    const Result r = run->finish();
    INFO(r.output);
    CHECK(r.exit_code == kRefused);
    CHECK(r.output.find("Not Allowed By Security") != std::string::npos);
  }
}

TEST_CASE("console-room2 cannot command or disarm room1", "[security][dds]") {
  secured_daemon();
  // In room1's partition: refused by its grant.
  Run into_room1 = probe(site().security_xml("console-room2"), "console2-room1",
                         {"writer", "command", "--room", "room1", "--wait-ms", "0"});
  Run disarm_room1 = probe(site().security_xml("console-room2"), "console2-disarm-room1",
                           {"writer", "disarm", "--room", "room1", "--wait-ms", "0"});
  // room1's own console disarms room1: its daemon's disarm reader matches.
  Run disarm_twin = probe(site().security_xml("console-room1"), "console1-disarm-twin",
                          {"writer", "disarm", "--room", "room1", "--wait-ms", "1500"});
  // In its own partition with room1's key: allowed there, but room1's daemon never sees it.
  Run keyed_room1 = probe(site().security_xml("console-room2"), "console2-key-room1",
                          {"writer", "command", "--room", "room2", "--key-room", "room1", "--wait-ms", kWaitMs});
  Run twin = probe(site().security_xml("console-room1"), "console1-twin",
                   {"writer", "command", "--room", "room1", "--wait-ms", "1500"});
  CHECK(into_room1.finish().exit_code == kRefused);
  CHECK(disarm_room1.finish().exit_code == kRefused);
  CHECK(keyed_room1.finish().exit_code == kUnmatched);
  CHECK(twin.finish().exit_code == kMatched);
  CHECK(disarm_twin.finish().exit_code == kMatched);
}

TEST_CASE("daemon-room2 cannot write room1's decisions", "[security][dds]") {
  secured_daemon();
  Run into_room1 = probe(site().security_xml("daemon-room2"), "daemon2-room1",
                         {"writer", "decision", "--room", "room1", "--wait-ms", "0"});
  Run keyed_room1 = probe(site().security_xml("daemon-room2"), "daemon2-key-room1",
                          {"writer", "decision", "--room", "room2", "--key-room", "room1", "--wait-ms", kWaitMs});
  Run linac = probe(site().security_xml("linac-room1"), "linac-reader-3",
                    {"reader", "decision", "--room", "room1", "--wait-ms", kWaitMs});
  const Result r = into_room1.finish();
  CHECK(r.exit_code == kRefused);
  // Its own room's partition is allowed (the twin): created, but room1's LINAC never matches it.
  const Result k = keyed_room1.finish();
  CHECK(k.output.find("created") != std::string::npos);
  CHECK(k.exit_code == kUnmatched);
  const Result l = linac.finish();
  CHECK(l.exit_code == kMatched);
  CHECK(l.output.find("rooms=room1 matched_max=1") != std::string::npos);
}

TEST_CASE("a certificate of another CA never completes the handshake", "[security][dds]") {
  secured_daemon();
  Run command = probe(site().other_ca_xml("console-room1"), "other-ca-command",
                      {"writer", "command", "--room", "room1", "--wait-ms", kWaitMs});
  Run reader = probe(site().other_ca_xml("linac-room1"), "other-ca-linac",
                     {"reader", "decision", "--room", "room1", "--wait-ms", kWaitMs});
  Run twin = probe(site().security_xml("console-room1"), "console1-twin-2",
                   {"writer", "command", "--room", "room1", "--wait-ms", "1500"});
  CHECK(command.finish().exit_code == kUnmatched);
  CHECK(reader.finish().exit_code == kUnmatched);
  CHECK(twin.finish().exit_code == kMatched);
}

TEST_CASE("an expired certificate is refused", "[security][dds]") {
  secured_daemon();
  Run command =
      probe(site().expired_xml(), "expired-command", {"writer", "command", "--room", "room1", "--wait-ms", kWaitMs});
  const Result r = command.finish();
  // Cyclone checks its own certificate when the participant is created.
  CHECK(r.exit_code == kNoParticipant);
}
