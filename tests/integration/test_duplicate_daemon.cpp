// One respgated per room, with real processes:
//   - a second daemon for a room already served refuses to start: exit code 69 with a message
//     naming the room, whether the first one is seen over DDS or (same host, another DDS
//     domain) holds the room's lock file; it publishes no decision; a daemon for another room
//     starts beside them;
//   - two daemons of one room that did not see each other at start (the second started with
//     the test-only --skip-duplicate-check, as after a network partition that healed) both
//     hold with duplicate_daemon while the other's decisions come, and the survivor clears it
//     after the other stops.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <map>
#include <set>
#include <vector>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"

using namespace respgate;

namespace {

using test::now_ns;

constexpr int kExitRoomServed = 69;

struct Seen {
  respgate_v1_GatingDecision d;
  dds_instance_handle_t writer;
  std::int64_t at_ns;
};

std::vector<std::string> env_for(int domain, const std::string& runtime_dir = {}) {
  std::vector<std::string> env{"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)};
  if (!runtime_dir.empty()) env.push_back("RUNTIME_DIRECTORY=" + runtime_dir);
  return env;
}

// Decisions of room from the reader until until_ns or done().
void collect(ipc::Reader<respgate_v1_GatingDecision>& reader, const std::string& room, std::vector<Seen>& out,
             std::int64_t until_ns, const std::function<bool()>& done = nullptr) {
  while (now_ns() < until_ns && !(done && done())) {
    reader.take_each(std::chrono::milliseconds(20),
                     [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t& info) {
                       if (ipc::bounded_view(d.room_id) == room) out.push_back({d, info.publication_handle, now_ns()});
                     });
  }
}

}  // namespace

TEST_CASE("respgated: a second daemon for a served room refuses to start with exit code 69") {
  const int domain = 100 + static_cast<int>((getpid() + 83) % 100);
  const int other_domain = 100 + static_cast<int>((getpid() + 84) % 100);
  const std::string runtime_dir = test::temp_path("dup-run");
  mkdir(runtime_dir.c_str(), 0750);
  const std::string config = test::temp_path("dup.toml");
  test::write_file(config, "[daemon]\nroom_id = \"dup\"\n");
  ipc::Participant participant(ipc::Partition::room("dup"), static_cast<dds_domainid_t>(domain));
  const auto qos = ipc::qos::decision_monitor_reader();
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());

  test::ChildProcess first({test::respgated_path(), "--config", config}, env_for(domain, runtime_dir),
                           test::temp_path("dup-first.log"));
  REQUIRE(first.started());
  std::vector<Seen> seen;
  collect(decisions, "dup", seen, now_ns() + 20'000'000'000, [&] { return seen.size() > 20; });
  REQUIRE(seen.size() > 20);

  SECTION("seen over DDS") {
    test::ChildProcess second({test::respgated_path(), "--config", config}, env_for(domain),
                              test::temp_path("dup-second.log"));
    REQUIRE(second.started());
    int code = -2;
    const std::int64_t start = now_ns();
    while (now_ns() - start < 20'000'000'000) {
      collect(decisions, "dup", seen, now_ns() + 100'000'000);
      code = second.poll_exit();
      if (code != -1) break;
    }
    const std::string log = second.log();
    INFO("second daemon's log:\n" << log);
    CHECK(code == kExitRoomServed);
    CHECK(log.find("room dup is served already by another respgated seen over DDS") != std::string::npos);
  }
  SECTION("same host, another DDS domain: the room's lock file") {
    test::ChildProcess second({test::respgated_path(), "--config", config}, env_for(other_domain, runtime_dir),
                              test::temp_path("dup-second.log"));
    REQUIRE(second.started());
    const int code = second.wait_exit(std::chrono::seconds(20));
    const std::string log = second.log();
    INFO("second daemon's log:\n" << log);
    CHECK(code == kExitRoomServed);
    CHECK(log.find("room dup is served already by another process on this host (lock file " + runtime_dir +
                   "/respgated-dup.lock, pid " + std::to_string(first.pid()) + ")") != std::string::npos);
  }
  collect(decisions, "dup", seen, now_ns() + 500'000'000);
  std::set<dds_instance_handle_t> writers;
  for (const auto& s : seen) writers.insert(s.writer);
  CHECK(writers.size() == 1);  // the refused daemon published nothing

  // Another room starts beside it, on the same domain and host.
  const std::string other_config = test::temp_path("dup-other.toml");
  test::write_file(other_config, "[daemon]\nroom_id = \"dup-other\"\n");
  test::ChildProcess neighbour({test::respgated_path(), "--config", other_config}, env_for(domain, runtime_dir),
                               test::temp_path("dup-other.log"));
  std::vector<Seen> other_room;
  ipc::Participant other_participant(ipc::Partition::room("dup-other"), static_cast<dds_domainid_t>(domain));
  ipc::Reader<respgate_v1_GatingDecision> other_decisions(other_participant, qos.get());
  collect(other_decisions, "dup-other", other_room, now_ns() + 20'000'000'000, [&] { return other_room.size() > 5; });
  CHECK(other_room.size() > 5);
  neighbour.signal(SIGTERM);
  CHECK(neighbour.wait_exit(std::chrono::seconds(10)) == 0);
  first.signal(SIGTERM);
  INFO("first daemon's log:\n" << first.log());
  CHECK(first.wait_exit(std::chrono::seconds(10)) == 0);
}

TEST_CASE("respgated: two daemons of one room that missed each other at start both hold duplicate_daemon") {
  const int domain = 100 + static_cast<int>((getpid() + 89) % 100);
  const std::string config = test::temp_path("dup2.toml");
  test::write_file(config, "[daemon]\nroom_id = \"dup2\"\n");
  ipc::Participant participant(ipc::Partition::room("dup2"), static_cast<dds_domainid_t>(domain));
  const auto qos = ipc::qos::decision_monitor_reader();
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());

  test::ChildProcess a({test::respgated_path(), "--config", config, "--arm-at-start"}, env_for(domain),
                       test::temp_path("dup2-a.log"));
  REQUIRE(a.started());
  std::vector<Seen> seen;
  collect(decisions, "dup2", seen, now_ns() + 20'000'000'000, [&] { return seen.size() > 20; });
  REQUIRE(seen.size() > 20);
  const dds_instance_handle_t writer_a = seen.back().writer;
  for (const auto& s : seen) CHECK((s.d.hold_reasons & kHoldDuplicateDaemon) == 0);

  test::ChildProcess b({test::respgated_path(), "--config", config, "--arm-at-start", "--skip-duplicate-check"},
                       env_for(domain), test::temp_path("dup2-b.log"));
  REQUIRE(b.started());
  const std::size_t before_b = seen.size();
  // Both hold once each sees the other: then every decision of both holds, with the reason.
  std::map<dds_instance_handle_t, std::int64_t> first_duplicate_ns;
  collect(decisions, "dup2", seen, now_ns() + 20'000'000'000, [&] {
    for (std::size_t i = before_b; i < seen.size(); ++i)
      if ((seen[i].d.hold_reasons & kHoldDuplicateDaemon) && !first_duplicate_ns.count(seen[i].writer))
        first_duplicate_ns[seen[i].writer] = seen[i].at_ns;
    return first_duplicate_ns.size() == 2;
  });
  INFO("daemon a's log:\n" << a.log() << "\ndaemon b's log:\n" << b.log());
  REQUIRE(first_duplicate_ns.size() == 2);
  const std::int64_t both_ns = std::max(first_duplicate_ns.begin()->second, first_duplicate_ns.rbegin()->second);
  collect(decisions, "dup2", seen, now_ns() + 3'000'000'000);
  std::size_t held_without_reason = 0, beam_on = 0, after_both = 0;
  for (const auto& s : seen) {
    if (s.at_ns <= both_ns + 100'000'000) continue;
    ++after_both;
    if (s.d.beam_enable) ++beam_on;
    if (!(s.d.hold_reasons & kHoldDuplicateDaemon)) ++held_without_reason;
  }
  INFO(after_both << " decisions while both ran");
  CHECK(after_both > 60);  // both at 20 Hz for 3 s
  CHECK(beam_on == 0);
  CHECK(held_without_reason == 0);
  CHECK(b.log().find("another respgated") != std::string::npos);
  CHECK(a.log().find("another respgated") != std::string::npos);

  // b goes: a clears duplicate_daemon (2 s after b's last decision).
  b.signal(SIGTERM);
  CHECK(b.wait_exit(std::chrono::seconds(10)) == 0);
  const std::int64_t b_gone_ns = now_ns();
  std::int64_t cleared_ns = 0;
  collect(decisions, "dup2", seen, now_ns() + 10'000'000'000, [&] {
    for (auto it = seen.rbegin(); it != seen.rend() && it->at_ns > b_gone_ns; ++it)
      if (it->writer == writer_a && !(it->d.hold_reasons & kHoldDuplicateDaemon)) cleared_ns = it->at_ns;
    return cleared_ns != 0;
  });
  REQUIRE(cleared_ns != 0);
  std::printf("duplicate_daemon cleared %.2f s after the other daemon stopped\n",
              static_cast<double>(cleared_ns - b_gone_ns) * 1e-9);
  CHECK(a.log().find("duplicate_daemon cleared") != std::string::npos);
  a.signal(SIGTERM);
  CHECK(a.wait_exit(std::chrono::seconds(10)) == 0);
}
