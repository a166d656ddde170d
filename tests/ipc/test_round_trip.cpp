// Writer -> reader round trips of the three topic types on loopback, and keying by room.
#include "dds_test_env.hpp"
#include "samples.hpp"

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/writer.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <map>
#include <set>
#include <string>
#include <vector>

using namespace respgate::ipc;
using namespace respgate::ipc::test;
using namespace std::chrono_literals;

namespace {

constexpr auto kFramePeriod = 50ms;

// Takes from reader until want samples arrived or timeout passed; returns copies.
template <class T>
std::vector<T> take_copies(Reader<T>& reader, std::size_t want, std::chrono::milliseconds timeout = 5s) {
  std::vector<T> got;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (got.size() < want && std::chrono::steady_clock::now() < deadline) {
    reader.take_each(100ms, [&](const T& s, const dds_sample_info_t&) { got.push_back(s); });
  }
  return got;
}

}  // namespace

TEST_CASE("RespiratorySample round trip with a caller-owned region buffer", "[ipc][dds]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room1"), kDomainSampleRoundTrip);
  Participant sub(Partition::room("room1"), kDomainSampleRoundTrip);
  Writer<respgate_v1_RespiratorySample> writer(pub, qos::sample_writer().get());
  Reader<respgate_v1_RespiratorySample> reader(sub, qos::sample_reader().get());
  REQUIRE(eventually([&] { return writer.matched_subscriptions() == 1; }));
  CHECK(reader.matched_publications() == 1);

  // The publisher's way: regions live in its own array, the sequence only points at them.
  respgate_v1_RegionSignal regions[3]{};
  const char* names[3] = {"thorax", "abdomen", "a_region_name_longer_than_31_characters"};
  for (int i = 0; i < 3; ++i) {
    copy_bounded(regions[i].name, names[i]);
    regions[i].displacement_mm = 1.5f * static_cast<float>(i + 1);
    regions[i].volume_ml = 100.0f * static_cast<float>(i + 1);
    regions[i].valid_points = 1000u + static_cast<uint32_t>(i);
    regions[i].fit_residual_mm = 0.25f;
  }
  respgate_v1_RespiratorySample sample{};
  copy_bounded(sample.room_id, "room1");
  sample.frame_seq = 77;
  sample.capture_ns = 123'456'789;
  sample.capture_utc_ns = 1'700'000'000'123'456'789;
  sample.regions._buffer = regions;
  sample.regions._maximum = 3;
  sample.regions._length = 3;
  sample.regions._release = false;  // never freed by DDS
  sample.breathing_rate_bpm = 14.5f;
  writer.write(sample);
  writer.write(sample);  // the array is untouched by the first write

  // Read the regions out while the loan is held (they belong to the reader's buffers).
  struct Got {
    uint64_t frame_seq;
    int64_t capture_ns, capture_utc_ns;
    float rate;
    std::string room;
    std::vector<respgate_v1_RegionSignal> regions;
  };
  std::vector<Got> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (got.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    reader.take_each(100ms, [&](const respgate_v1_RespiratorySample& s, const dds_sample_info_t&) {
      got.push_back({s.frame_seq, s.capture_ns, s.capture_utc_ns, s.breathing_rate_bpm,
                     std::string(bounded_view(s.room_id)),
                     std::vector<respgate_v1_RegionSignal>(s.regions._buffer, s.regions._buffer + s.regions._length)});
    });
  }
  REQUIRE(got.size() == 2);
  for (const Got& g : got) {
    CHECK(g.room == "room1");
    CHECK(g.frame_seq == 77);
    CHECK(g.capture_ns == 123'456'789);
    CHECK(g.capture_utc_ns == 1'700'000'000'123'456'789);
    CHECK(g.rate == 14.5f);
    REQUIRE(g.regions.size() == 3);
    CHECK(std::string(bounded_view(g.regions[0].name)) == "thorax");
    CHECK(std::string(bounded_view(g.regions[1].name)) == "abdomen");
    CHECK(bounded_view(g.regions[2].name).size() == 31);  // truncated to the IDL bound
    CHECK(g.regions[2].displacement_mm == 4.5f);
    CHECK(g.regions[2].volume_ml == 300.0f);
    CHECK(g.regions[1].valid_points == 1001u);
    CHECK(g.regions[0].fit_residual_mm == 0.25f);
  }
  CHECK(std::string(bounded_view(regions[0].name)) == "thorax");  // caller's array intact
}

TEST_CASE("GatingDecision round trip", "[ipc][dds]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room1"), kDomainDecisionRoundTrip);
  Participant sub(Partition::room("room1"), kDomainDecisionRoundTrip);
  Writer<respgate_v1_GatingDecision> writer(pub, qos::decision_writer(kFramePeriod).get());
  Reader<respgate_v1_GatingDecision> reader(sub, qos::decision_reader(kFramePeriod).get());
  REQUIRE(eventually([&] { return writer.matched_subscriptions() == 1; }));

  const respgate_v1_GatingDecision sent = make_decision("room1", 7);
  writer.write(sent);
  const auto got = take_copies(reader, 1);
  REQUIRE(got.size() == 1);
  const respgate_v1_GatingDecision& d = got[0];
  CHECK(std::string(bounded_view(d.room_id)) == "room1");
  CHECK(d.frame_seq == sent.frame_seq);
  CHECK(d.capture_ns == sent.capture_ns);
  CHECK(d.decision_ns == sent.decision_ns);
  CHECK(d.decision_utc_ns == sent.decision_utc_ns);
  CHECK(d.decision_seq == 7);
  CHECK(d.beam_enable == false);
  CHECK(d.hold_reasons == sent.hold_reasons);
  CHECK(std::string(bounded_view(d.gating_region)) == "abdomen");
  CHECK(std::string(bounded_view(d.gating_quantity)) == "displacement_mm");
  CHECK(d.gating_signal == 3.25f);
  CHECK(d.window_lower == -1.0f);
  CHECK(d.window_upper == 2.5f);
}

TEST_CASE("DaemonStatus round trip", "[ipc][dds]") {
  use_isolated_loopback();
  Participant pub(Partition::room("room1"), kDomainStatusRoundTrip);
  Participant sub(Partition::room("room1"), kDomainStatusRoundTrip);
  Writer<respgate_v1_DaemonStatus> writer(pub, qos::status_writer().get());
  Reader<respgate_v1_DaemonStatus> reader(sub, qos::status_reader().get());
  REQUIRE(eventually([&] { return writer.matched_subscriptions() == 1; }));

  respgate_v1_DaemonStatus sent{};
  copy_bounded(sent.room_id, "room1");
  sent.status_ns = 42;
  sent.status_utc_ns = 1'700'000'000'000'000'042;
  sent.wire_version = respgate_v1_WIRE_VERSION;
  copy_bounded(sent.version, "0.1.0");
  copy_bounded(sent.source, "sim: phantom 200x200 @ 20 Hz");
  copy_bounded(sent.state, "running");
  sent.armed = true;
  sent.frame_rate_hz = 19.97;
  sent.frames_received = 1234;
  sent.frames_dropped = 2;
  sent.decisions_published = 1232;
  sent.samples_dropped = 1;
  sent.processing_p50_us = 8100.5f;
  sent.processing_max_us = 15000.0f;
  sent.hold_reasons = respgate_v1_HOLD_OUT_OF_WINDOW;
  sent.realtime_scheduling = true;
  sent.capture_to_publish_p99_us = 2500.0f;
  writer.write(sent);

  const auto got = take_copies(reader, 1);
  REQUIRE(got.size() == 1);
  const respgate_v1_DaemonStatus& s = got[0];
  CHECK(std::string(bounded_view(s.room_id)) == "room1");
  CHECK(s.status_ns == 42);
  CHECK(s.status_utc_ns == sent.status_utc_ns);
  CHECK(s.wire_version == respgate_v1_WIRE_VERSION);
  CHECK(std::string(bounded_view(s.version)) == "0.1.0");
  CHECK(std::string(bounded_view(s.source)) == "sim: phantom 200x200 @ 20 Hz");
  CHECK(std::string(bounded_view(s.state)) == "running");
  CHECK(s.armed);
  CHECK(s.frame_rate_hz == 19.97);
  CHECK(s.frames_received == 1234);
  CHECK(s.frames_dropped == 2);
  CHECK(s.decisions_published == 1232);
  CHECK(s.samples_dropped == 1);
  CHECK(s.capture_to_publish_p99_us == 2500.0f);
  CHECK(s.processing_p50_us == 8100.5f);
  CHECK(s.processing_max_us == 15000.0f);
  CHECK(s.hold_reasons == respgate_v1_HOLD_OUT_OF_WINDOW);
  CHECK(s.realtime_scheduling);
}

TEST_CASE("a reader sees two rooms as two instances", "[ipc][dds]") {
  use_isolated_loopback();
  // Each room's writer in its own partition; an all-rooms reader (wildcard) sees both.
  Participant pub1(Partition::room("room1"), kDomainTwoRooms);
  Participant pub2(Partition::room("room2"), kDomainTwoRooms);
  Participant sub(Partition::all_rooms(), kDomainTwoRooms);
  Writer<respgate_v1_GatingDecision> writer1(pub1, qos::decision_writer(kFramePeriod).get());
  Writer<respgate_v1_GatingDecision> writer2(pub2, qos::decision_writer(kFramePeriod).get());
  Reader<respgate_v1_GatingDecision> reader(sub, qos::decision_reader(kFramePeriod).get());
  REQUIRE(eventually([&] { return reader.matched_publications() == 2; }));

  writer1.write(make_decision("room1", 1));
  writer2.write(make_decision("room2", 2));
  writer1.write(make_decision("room1", 3));

  // Keep-last 1 is per instance: the newest of each room survives, neither room evicts the other.
  std::map<std::string, uint64_t> newest_seq_by_room;
  std::set<dds_instance_handle_t> instances;
  const bool both = eventually(
      [&] {
        reader.take_each(50ms, [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t& info) {
          newest_seq_by_room[std::string(bounded_view(d.room_id))] = d.decision_seq;
          instances.insert(info.instance_handle);
        });
        const auto room1 = newest_seq_by_room.find("room1");
        return newest_seq_by_room.size() == 2 && room1 != newest_seq_by_room.end() && room1->second == 3;
      },
      5s);
  REQUIRE(both);
  CHECK(newest_seq_by_room["room2"] == 2);
  CHECK(instances.size() == 2);
}
