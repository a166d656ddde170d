// Commands under a flood: 20,000 commands from 40 issuers (each a participant of its own,
// paced over 15 s) while an operator works:
//   - a real `respgatectl arm` and `respgatectl disarm` are answered (accepted) during the flood;
//   - disarms of the operator's own are applied (the decisions hold not_armed) and acknowledged;
//     the latency from the command's write to the first decision holding not_armed is printed
//     (the figure in the README; not asserted: a loaded machine is not a real-time host);
//   - the daemon drops what the flooders send beyond their rate limit (counted in
//     DaemonStatus.commands_rate_limited, logged as summaries, not one line per command);
//   - its resident memory stays bounded (printed before, at most during, and after).
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "command_message.hpp"
#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

using namespace respgate;

namespace {

using test::now_ns;

constexpr int kFlooders = 40;
constexpr int kPerFlooder = 500;  // 20,000 in all
constexpr std::int64_t kFloodSpanNs = 15'000'000'000;

const char* kConfig = R"(
[daemon]
room_id = "flood"
realtime = false
[sim]
rate_bpm = 20.0
abdomen_amplitude_mm = 10.0
)";

double rss_mb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      double kb = 0;
      in >> kb;
      return kb / 1024.0;
    }
    std::getline(in, key);
  }
  return -1.0;
}

// Every decision of room "flood", collected by a thread of its own.
struct Decisions {
  std::mutex mutex;
  std::vector<respgate_v1_GatingDecision> all;
  // The first decision made at or after t_ns that satisfies pred, waiting up to timeout.
  template <class P>
  std::optional<respgate_v1_GatingDecision> first_after(std::int64_t t_ns, P pred, std::int64_t timeout_ns) {
    const std::int64_t end = now_ns() + timeout_ns;
    std::size_t seen = 0;
    while (now_ns() < end) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (; seen < all.size(); ++seen)
          if (all[seen].decision_ns >= t_ns && pred(all[seen])) return all[seen];
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }
};

bool not_armed(const respgate_v1_GatingDecision& d) { return (d.hold_reasons & kHoldNotArmed) != 0; }

respgate_v1_Command make_command(const char* issuer, std::uint64_t id, const char* kind, double lower, double upper) {
  return test::command_message("flood", issuer, id, kind, lower, upper);
}

// One flooder: its own participant and issuer; refused kinds only (never arm or disarm, so that
// what the operator does is what the test sees).
void flood(int domain, int index, std::atomic<int>& ready, std::atomic<bool>& go, std::atomic<std::uint64_t>& written) {
  ipc::Participant participant(ipc::Partition::room("flood"), static_cast<dds_domainid_t>(domain));
  ipc::Writer<respgate_v1_Command> writer(participant, ipc::qos::command_writer().get());
  const std::int64_t match_end = now_ns() + 20'000'000'000;
  while (writer.matched_subscriptions() == 0 && now_ns() < match_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ready.fetch_add(1);
  while (!go.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const std::string issuer = "flood-" + std::to_string(index);
  const std::int64_t start = now_ns();
  for (int i = 0; i < kPerFlooder; ++i) {
    static const char* kinds[] = {"set_amplitude_window", "set_phase_window", "reset_baseline", "bogus"};
    const char* kind = kinds[i % 4];
    const double lower = i % 4 == 1 ? 0.1 : -1000.0, upper = i % 4 == 1 ? 0.9 : 1000.0;
    try {
      writer.write(make_command(issuer.c_str(), static_cast<std::uint64_t>(i) + 1, kind, lower, upper));
      written.fetch_add(1);
    } catch (const std::exception&) {
    }
    // Paced so that the flood lasts while the operator works (each thread 33 commands/s).
    const std::int64_t due = start + kFloodSpanNs * (i + 1) / kPerFlooder;
    while (now_ns() < due) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

int run_ctl(const std::vector<std::string>& args, int domain, const std::string& log, std::string& output,
            double& seconds) {
  std::vector<std::string> argv{test::respgatectl_path(), "--room", "flood"};
  argv.insert(argv.end(), args.begin(), args.end());
  const std::int64_t t0 = now_ns();
  test::ChildProcess ctl(argv, {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, log);
  const int rc = ctl.wait_exit(std::chrono::seconds(20));
  seconds = static_cast<double>(now_ns() - t0) * 1e-9;
  output = ctl.log();
  return rc;
}

}  // namespace

TEST_CASE("a flood of 20,000 commands: the operator's arm and disarm get through, memory stays bounded") {
  const int domain = 200 + static_cast<int>((getpid() + 15) % 30);
  const std::string config_path = test::temp_path("flood.toml");
  test::write_file(config_path, kConfig);
  test::ChildProcess daemon({test::respgated_path(), "--config", config_path},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("flood.log"));
  REQUIRE(daemon.started());

  ipc::Participant participant(ipc::Partition::room("flood"), static_cast<dds_domainid_t>(domain));
  Decisions decisions;
  std::atomic<bool> collecting{true};
  std::thread collector([&] {
    const auto qos = ipc::qos::decision_reader(std::chrono::milliseconds(50));
    ipc::Reader<respgate_v1_GatingDecision> reader(participant, qos.get());
    while (collecting.load())
      reader.take_each(std::chrono::milliseconds(5),
                       [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                         if (ipc::bounded_view(d.room_id) != "flood") return;
                         std::lock_guard<std::mutex> lock(decisions.mutex);
                         decisions.all.push_back(d);
                       });
  });
  struct Joiner {
    std::atomic<bool>& flag;
    std::thread& t;
    ~Joiner() {
      flag = false;
      if (t.joinable()) t.join();
    }
  } join_collector{collecting, collector};

  REQUIRE(decisions.first_after(
      0, [](const auto&) { return true; }, 20'000'000'000));
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the daemon settled
  const double rss_before = rss_mb(daemon.pid());

  // The operator's own command writer (and ack reader), matched before the flood starts.
  ipc::Writer<respgate_v1_Command> operator_commands(participant, ipc::qos::command_writer().get());
  ipc::Reader<respgate_v1_CommandAck> operator_acks(participant, ipc::qos::command_ack_reader().get());
  const std::int64_t match_end = now_ns() + 10'000'000'000;
  while ((operator_commands.matched_subscriptions() == 0 || operator_acks.matched_publications() == 0) &&
         now_ns() < match_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  REQUIRE(operator_commands.matched_subscriptions() > 0);

  std::atomic<int> ready{0};
  std::atomic<bool> go{false};
  std::atomic<std::uint64_t> written{0};
  std::vector<std::thread> flooders;
  for (int i = 0; i < kFlooders; ++i)
    flooders.emplace_back(flood, domain, i, std::ref(ready), std::ref(go), std::ref(written));
  const std::int64_t ready_end = now_ns() + 30'000'000'000;
  while (ready.load() < kFlooders && now_ns() < ready_end) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  REQUIRE(ready.load() == kFlooders);
  go = true;
  const std::int64_t flood_start = now_ns();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));

  double rss_max = rss_before;
  const auto sample_rss = [&] { rss_max = std::max(rss_max, rss_mb(daemon.pid())); };

  // A real respgatectl arm, in the flood.
  std::string out;
  double arm_s = 0.0;
  const int arm_rc = run_ctl({"arm", "--timeout", "10"}, domain, test::temp_path("flood-arm.log"), out, arm_s);
  INFO("respgatectl arm: " << out);
  CHECK(arm_rc == 0);
  CHECK(out.find("accepted\n") != std::string::npos);
  sample_rss();
  REQUIRE(decisions.first_after(
      now_ns() - 1'000'000'000, [](const auto& d) { return !not_armed(d); }, 5'000'000'000));

  // A real respgatectl disarm, in the flood: answered, and the gate holds.
  double disarm_s = 0.0;
  const std::int64_t t_disarm = now_ns();
  const int disarm_rc =
      run_ctl({"disarm", "--timeout", "10"}, domain, test::temp_path("flood-disarm.log"), out, disarm_s);
  INFO("respgatectl disarm: " << out);
  CHECK(disarm_rc == 0);
  CHECK(out.find("accepted\n") != std::string::npos);
  const auto ctl_held = decisions.first_after(t_disarm, not_armed, 5'000'000'000);
  REQUIRE(ctl_held);
  const std::int64_t t_after = now_ns();
  CHECK_FALSE(decisions.first_after(
      t_after, [](const auto& d) { return !not_armed(d); }, 500'000'000));
  const bool ctl_in_flood = now_ns() - flood_start < kFloodSpanNs;
  sample_rss();

  // The operator's own disarms (and arms between them): write -> first decision holding not_armed.
  std::vector<double> latencies_ms;
  std::uint64_t id = 1;
  const auto send = [&](const char* kind) -> std::optional<respgate_v1_CommandAck> {
    const respgate_v1_Command c = make_command("operator", id++, kind, 0.0, 0.0);
    operator_commands.write(c);
    std::optional<respgate_v1_CommandAck> ack;
    const std::int64_t end = now_ns() + 5'000'000'000;
    while (!ack && now_ns() < end)
      operator_acks.take_each(std::chrono::milliseconds(10),
                              [&](const respgate_v1_CommandAck& a, const dds_sample_info_t&) {
                                if (ipc::bounded_view(a.issuer) == "operator" && a.command_id == c.command_id) ack = a;
                              });
    return ack;
  };
  int in_flood = 0;
  for (int round = 0; round < 5; ++round) {
    const auto arm = send("arm");
    REQUIRE(arm);
    CHECK(arm->accepted);
    REQUIRE(decisions.first_after(
        now_ns() - 200'000'000, [](const auto& d) { return !not_armed(d); }, 5'000'000'000));
    const std::int64_t t_write = now_ns();
    const auto ack = send("disarm");
    REQUIRE(ack);
    CHECK(ack->accepted);
    CHECK_FALSE(ack->armed);
    const auto held = decisions.first_after(t_write, not_armed, 5'000'000'000);
    REQUIRE(held);
    latencies_ms.push_back(static_cast<double>(held->decision_ns - t_write) * 1e-6);
    // Every decision made after the ack holds.
    const std::int64_t t_ack = now_ns();
    CHECK_FALSE(decisions.first_after(
        t_ack, [](const auto& d) { return !not_armed(d); }, 300'000'000));
    sample_rss();
    if (t_write - flood_start < kFloodSpanNs) ++in_flood;
  }
  for (auto& t : flooders) t.join();
  const double flood_s = static_cast<double>(now_ns() - flood_start) * 1e-9;
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the daemon takes what is left
  const double rss_after = rss_mb(daemon.pid());
  rss_max = std::max(rss_max, rss_after);

  // The status counts what the rate limit dropped.
  std::uint64_t rate_limited = 0;
  {
    ipc::Reader<respgate_v1_DaemonStatus> status(participant, ipc::qos::status_reader().get());
    const std::int64_t end = now_ns() + 5'000'000'000;
    while (now_ns() < end && rate_limited == 0)
      status.take_each(std::chrono::milliseconds(100),
                       [&](const respgate_v1_DaemonStatus& s, const dds_sample_info_t&) {
                         rate_limited = std::max<std::uint64_t>(rate_limited, s.commands_rate_limited);
                       });
  }

  std::sort(latencies_ms.begin(), latencies_ms.end());
  std::printf("flood: %llu commands from %d issuers in %.1f s (respgatectl disarm %s the flood)\n",
              static_cast<unsigned long long>(written.load()), kFlooders, flood_s, ctl_in_flood ? "during" : "after");
  std::printf(
      "flood: respgatectl arm answered in %.2f s, respgatectl disarm in %.2f s (process start, discovery, answer)\n",
      arm_s, disarm_s);
  std::printf(
      "flood: disarm latency, command write -> first decision holding not_armed: min %.1f ms, median %.1f ms, "
      "max %.1f ms (%zu disarms, %d of them during the flood)\n",
      latencies_ms.front(), latencies_ms[latencies_ms.size() / 2], latencies_ms.back(), latencies_ms.size(), in_flood);
  std::printf(
      "flood: daemon RSS %.1f MB before, %.1f MB at most, %.1f MB after; %llu commands dropped by the rate limit\n",
      rss_before, rss_max, rss_after, static_cast<unsigned long long>(rate_limited));

  CHECK(written.load() == static_cast<std::uint64_t>(kFlooders * kPerFlooder));
  // 40 issuers at 33/s against 10/s each (fewer reach the limit when the daemon's reader has
  // overwritten a flooder's older commands on a busy machine: that is the bound working too).
  CHECK(rate_limited > 1'000);
  CHECK(rss_max - rss_before < 40.0);  // it grew by 69 MB when the reader kept every command

  daemon.signal(SIGTERM);
  CHECK(daemon.wait_exit(std::chrono::seconds(15)) == 0);
  const std::string log = daemon.log();
  std::size_t flood_lines = 0;
  for (std::size_t at = log.find("from flood-"); at != std::string::npos; at = log.find("from flood-", at + 1))
    ++flood_lines;
  INFO("daemon log lines about flood commands: " << flood_lines);
  CHECK(log.find("rate limit (") != std::string::npos);  // the summary
  // Two lines (received, answered) per command taken, none per command dropped.
  CHECK(flood_lines <= 2 * (written.load() - rate_limited) + 100);
}

TEST_CASE("more command issuers than the reader holds: a disarm on its own topic still gets through") {
  const int domain = 200 + static_cast<int>((getpid() + 17) % 30);
  const std::string config_path = test::temp_path("flood-issuers.toml");
  test::write_file(config_path, kConfig);
  test::ChildProcess daemon({test::respgated_path(), "--config", config_path},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("flood-issuers.log"));
  REQUIRE(daemon.started());
  ipc::Participant participant(ipc::Partition::room("flood"), static_cast<dds_domainid_t>(domain));
  const auto decision_qos = ipc::qos::decision_reader(std::chrono::milliseconds(50));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, decision_qos.get());
  ipc::Writer<respgate_v1_Command> commands(participant, ipc::qos::command_writer().get());
  ipc::Writer<respgate_v1_Disarm> disarms(participant, ipc::qos::disarm_writer().get());
  ipc::Reader<respgate_v1_CommandAck> acks(participant, ipc::qos::command_ack_reader().get());
  const std::int64_t match_end = now_ns() + 20'000'000'000;
  while ((commands.matched_subscriptions() == 0 || disarms.matched_subscriptions() == 0 ||
          acks.matched_publications() == 0) &&
         now_ns() < match_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  REQUIRE(disarms.matched_subscriptions() > 0);
  // The newest decision's hold mask, waiting up to timeout for one made after t_ns.
  const auto decision_after = [&](std::int64_t t_ns, bool want_not_armed, std::int64_t timeout_ns) -> std::int64_t {
    const std::int64_t end = now_ns() + timeout_ns;
    std::int64_t found = -1;
    while (found < 0 && now_ns() < end)
      decisions.take_each(std::chrono::milliseconds(2),
                          [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                            if (found < 0 && d.decision_ns >= t_ns && not_armed(d) == want_not_armed)
                              found = d.decision_ns;
                          });
    return found;
  };
  commands.write(make_command("operator", 1, "arm", 0.0, 0.0));
  REQUIRE(decision_after(now_ns(), false, 10'000'000'000) > 0);

  const double rss_before = rss_mb(daemon.pid());
  // One participant writing for 4096 issuers (instances) at once, as fast as it can.
  constexpr int kIssuers = 4096;
  std::atomic<bool> flooding{true};
  std::atomic<int> issuers_written{0};
  std::thread flooder([&] {
    ipc::Participant p(ipc::Partition::room("flood"), static_cast<dds_domainid_t>(domain));
    ipc::Writer<respgate_v1_Command> w(p, ipc::qos::command_writer().get());
    while (w.matched_subscriptions() == 0 && flooding.load())
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    for (int round = 1; flooding.load(); ++round)
      for (int i = 0; i < kIssuers && flooding.load(); ++i) {
        const std::string issuer = "many-" + std::to_string(i);
        try {
          w.write(make_command(issuer.c_str(), static_cast<std::uint64_t>(round), "bogus", 0.0, 0.0));
        } catch (const std::exception&) {  // the writer blocked past its 100 ms: go on
        }
        if (round == 1) issuers_written.store(i + 1);
      }
  });
  struct Stop {
    std::atomic<bool>& flag;
    std::thread& t;
    ~Stop() {
      flag = false;
      if (t.joinable()) t.join();
    }
  } stop_flooder{flooding, flooder};
  const std::int64_t flood_end = now_ns() + 30'000'000'000;
  while (issuers_written.load() < kIssuers && now_ns() < flood_end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  INFO("issuers written: " << issuers_written.load());
  REQUIRE(issuers_written.load() == kIssuers);

  respgate_v1_Disarm d{};
  ipc::copy_bounded(d.room_id, "flood");
  ipc::copy_bounded(d.issuer, "operator");
  d.command_id = 2;
  const std::int64_t t_write = now_ns();
  disarms.write(d);
  const std::int64_t held_ns = decision_after(t_write, true, 5'000'000'000);
  REQUIRE(held_ns > 0);
  bool acked = false;
  const std::int64_t ack_end = now_ns() + 5'000'000'000;
  while (!acked && now_ns() < ack_end)
    acks.take_each(std::chrono::milliseconds(10), [&](const respgate_v1_CommandAck& a, const dds_sample_info_t&) {
      acked = acked || (ipc::bounded_view(a.issuer) == "operator" && a.command_id == 2 && a.accepted && !a.armed);
    });
  CHECK(acked);
  std::printf(
      "flood of %d issuers: disarm on its topic, write -> first decision holding not_armed: %.1f ms; "
      "daemon RSS %.1f MB before the flood, %.1f MB after\n",
      kIssuers, static_cast<double>(held_ns - t_write) * 1e-6, rss_before, rss_mb(daemon.pid()));
  flooding = false;
  flooder.join();
  daemon.signal(SIGTERM);
  CHECK(daemon.wait_exit(std::chrono::seconds(15)) == 0);
  const std::string log = daemon.log();
  INFO(log.substr(log.size() > 3000 ? log.size() - 3000 : 0));
  CHECK(log.find("samples rejected") == std::string::npos);  // the command reader held every issuer
}
