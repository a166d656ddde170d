// Behaviour of the decision (and status) QoS: late joiners, liveliness of the decision writer.
#include "dds_test_env.hpp"
#include "samples.hpp"

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/writer.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <optional>
#include <thread>
#include <vector>

using namespace respgate::ipc;
using namespace respgate::ipc::test;
using namespace std::chrono_literals;

namespace {

constexpr auto kFramePeriod = 50ms;  // deadline 100 ms, lease 150 ms

using DecisionWriter = Writer<respgate_v1_GatingDecision>;
using DecisionReader = Reader<respgate_v1_GatingDecision>;

std::vector<uint64_t> take_decision_seqs(DecisionReader& reader, std::chrono::nanoseconds wait) {
  std::vector<uint64_t> seqs;
  reader.take_each(
      wait, [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) { seqs.push_back(d.decision_seq); });
  return seqs;
}

}  // namespace

TEST_CASE("a late-joining reader receives the last decision and the last status", "[ipc][dds][qos]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room1"), kDomainLateJoiner);
  DecisionWriter writer(pub, qos::decision_writer(kFramePeriod).get());
  Writer<respgate_v1_DaemonStatus> status_writer(pub, qos::status_writer().get());
  for (uint64_t seq = 1; seq <= 5; ++seq) writer.write(make_decision("room1", seq));
  respgate_v1_DaemonStatus status{};
  copy_bounded(status.room_id, "room1");
  for (int64_t t = 1; t <= 3; ++t) {
    status.status_ns = t;
    status_writer.write(status);
  }
  REQUIRE(writer.matched_subscriptions() == 0);  // nobody was listening

  // Joins afterwards, on its own participant, as the LINAC client or respgatectl would.
  Participant sub(Partition::room("room1"), kDomainLateJoiner);
  DecisionReader reader(sub, qos::decision_reader(kFramePeriod).get());
  Reader<respgate_v1_DaemonStatus> status_reader(sub, qos::status_reader().get());

  std::vector<uint64_t> seqs;
  REQUIRE(eventually([&] {
    for (uint64_t s : take_decision_seqs(reader, 50ms)) seqs.push_back(s);
    return !seqs.empty();
  }));
  // Give any older decision the chance to (wrongly) arrive too.
  for (uint64_t s : take_decision_seqs(reader, 200ms)) seqs.push_back(s);
  CHECK(seqs == std::vector<uint64_t>{5});

  std::vector<int64_t> status_times;
  REQUIRE(eventually([&] {
    status_reader.take_each(50ms, [&](const respgate_v1_DaemonStatus& s, const dds_sample_info_t&) {
      status_times.push_back(s.status_ns);
    });
    return !status_times.empty();
  }));
  CHECK(status_times == std::vector<int64_t>{3});
}

TEST_CASE("liveliness_changed reports not-alive when the decision writer goes silent", "[ipc][dds][qos]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room1"), kDomainLivelinessLost);
  Participant sub(Partition::room("room1"), kDomainLivelinessLost);
  DecisionReader reader(sub, qos::decision_reader(kFramePeriod).get());
  DecisionWriter writer(pub, qos::decision_writer(kFramePeriod).get());
  REQUIRE(eventually([&] { return writer.matched_subscriptions() == 1; }));

  writer.write(make_decision("room1", 1));  // a write asserts MANUAL_BY_TOPIC liveliness
  REQUIRE(eventually([&] { return reader.liveliness_changed().alive_count == 1; }));
  const auto silent_since = std::chrono::steady_clock::now();
  // Consume it, as every client does.
  REQUIRE(eventually([&] { return take_decision_seqs(reader, 50ms) == std::vector<uint64_t>{1}; }));

  // The writer still exists but neither writes nor asserts: lost after the 150 ms lease.
  dds_liveliness_changed_status_t st{};
  REQUIRE(eventually(
      [&] {
        st = reader.liveliness_changed();
        return st.alive_count == 0;
      },
      3s));
  const auto noticed_after = std::chrono::steady_clock::now() - silent_since;
  CHECK(st.not_alive_count == 1);  // not-alive, not gone: a lost writer, not a deleted one
  CHECK(reader.matched_publications() == 1);
  CHECK(noticed_after < 2s);  // loose: the lease is 150 ms
  // The deadline (100 ms) is the second signal of a silent writer.
  CHECK(eventually([&] { return reader.deadline_missed().total_count > 0; }, 2s));

  // Writing again revives it.
  writer.write(make_decision("room1", 2));
  CHECK(eventually([&] {
    const auto s = reader.liveliness_changed();
    return s.alive_count == 1 && s.not_alive_count == 0;
  }));
}

TEST_CASE("assert_liveliness keeps a silent decision writer alive", "[ipc][dds][qos]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room1"), kDomainLivelinessAsserted);
  Participant sub(Partition::room("room1"), kDomainLivelinessAsserted);
  // A long frame period (lease 600 ms) and frequent asserts keep this robust on a noisy VM.
  constexpr auto kSlowFramePeriod = 200ms;
  DecisionReader reader(sub, qos::decision_reader(kSlowFramePeriod).get());
  DecisionWriter writer(pub, qos::decision_writer(kSlowFramePeriod).get());
  REQUIRE(eventually([&] { return writer.matched_subscriptions() == 1; }));
  writer.write(make_decision("room1", 1));
  REQUIRE(eventually([&] { return reader.liveliness_changed().alive_count == 1; }));

  const auto until = std::chrono::steady_clock::now() + 1500ms;  // 2.5 leases
  while (std::chrono::steady_clock::now() < until) {
    writer.assert_liveliness();
    std::this_thread::sleep_for(20ms);
  }
  const auto st = reader.liveliness_changed();
  CHECK(st.alive_count == 1);
  CHECK(st.not_alive_count == 0);
}

TEST_CASE("a cleanly deleted decision writer is gone, not lost", "[ipc][dds][qos]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room1"), kDomainCleanDelete);
  Participant sub(Partition::room("room1"), kDomainCleanDelete);
  DecisionReader reader(sub, qos::decision_reader(kFramePeriod).get());
  std::optional<DecisionWriter> writer;
  writer.emplace(pub, qos::decision_writer(kFramePeriod).get());
  REQUIRE(eventually([&] { return writer->matched_subscriptions() == 1; }));
  writer->write(make_decision("room1", 1));
  REQUIRE(eventually([&] { return reader.liveliness_changed().alive_count == 1; }));

  writer.reset();
  CHECK(eventually([&] { return reader.matched_publications() == 0; }));
  const auto st = reader.liveliness_changed();
  CHECK(st.alive_count == 0);
  CHECK(st.not_alive_count == 0);
}

TEST_CASE("the monitor's decision reader matches any frame rate and sees the writer's lease", "[ipc][dds][qos]") {
  use_isolated_loopback();
  Participant sub(Partition::all_rooms(), kDomainMonitorReader);
  DecisionReader monitor(sub, qos::decision_monitor_reader().get());
  Participant fast_pub(Partition::room("room1"), kDomainMonitorReader);
  Participant slow_pub(Partition::room("room2"), kDomainMonitorReader);
  DecisionWriter fast(fast_pub, qos::decision_writer(kFramePeriod).get());
  DecisionWriter slow(slow_pub, qos::decision_writer(500ms).get());
  REQUIRE(eventually([&] { return monitor.matched_publications() == 2; }));

  // The monitor requests a 3 s lease, but a writer is lost after its own (150 ms) lease.
  fast.write(make_decision("room1", 1));
  slow.write(make_decision("room2", 1));
  REQUIRE(eventually([&] { return monitor.liveliness_changed().alive_count == 2; }));
  const auto silent_since = std::chrono::steady_clock::now();
  slow.assert_liveliness();
  REQUIRE(eventually(
      [&] {
        slow.assert_liveliness();  // keep the slow one alive: only the fast one goes silent
        return monitor.liveliness_changed().not_alive_count == 1;
      },
      3s));
  CHECK(std::chrono::steady_clock::now() - silent_since < 2s);
}
