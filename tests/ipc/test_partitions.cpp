// Room partitions (ipc/partition.hpp) and the security state of an unsecured participant
// (ipc/security.hpp); the secured cases are in tests/security/.
#include "dds_test_env.hpp"
#include "samples.hpp"

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/security.hpp"
#include "ipc/writer.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

using namespace respgate::ipc;
using namespace respgate::ipc::test;
using namespace std::chrono_literals;

TEST_CASE("room ids become partitions respgate.ROOM; all rooms is the wildcard", "[ipc]") {
  CHECK(Partition::room("room1").name() == "respgate.room1");
  CHECK(Partition::room("room1").room_id() == "room1");
  CHECK_FALSE(Partition::room("room1").is_all_rooms());
  CHECK(Partition::all_rooms().name() == "respgate.*");
  CHECK(Partition::all_rooms().is_all_rooms());
  CHECK(Partition::room("Room_3-b.x").name() == "respgate.Room_3-b.x");
  CHECK(Partition::room(std::string(63, 'r')).name().size() == 9 + 63);
  // A wildcard, a separator or an empty id would let one room's grant cover others.
  for (const char* bad : {"", "room*", "room?", "room[1]", "room 1", "a/b", "r\\1"}) {
    INFO(bad);
    CHECK_FALSE(valid_room_id(bad));
    CHECK_THROWS_AS(Partition::room(bad), std::invalid_argument);
  }
  CHECK_THROWS_AS(Partition::room(std::string(64, 'r')), std::invalid_argument);
}

TEST_CASE("a room's reader sees only its room; an all-rooms participant has no writer", "[ipc][dds]") {
  use_isolated_loopback();
  Participant room1(Partition::room("room1"), kDomainRoomIsolation);
  Participant room2(Partition::room("room2"), kDomainRoomIsolation);
  Participant all(Partition::all_rooms(), kDomainRoomIsolation);
  const auto wq = qos::status_writer();
  const auto rq = qos::status_reader();
  Writer<respgate_v1_DaemonStatus> writer2(room2, wq.get());
  Reader<respgate_v1_DaemonStatus> reader1(room1, rq.get());
  Reader<respgate_v1_DaemonStatus> reader_all(all, rq.get());
  Writer<respgate_v1_DaemonStatus> writer1(room1, wq.get());

  // The twin in room1 matches room1's reader: the isolation is not a lack of discovery.
  REQUIRE(eventually([&] { return reader1.matched_publications() == 1; }));
  REQUIRE(eventually([&] { return reader_all.matched_publications() == 2; }));
  std::this_thread::sleep_for(300ms);  // time for a wrong match to show up
  CHECK(reader1.matched_publications() == 1);
  CHECK(writer2.matched_subscriptions() == 1);  // the all-rooms reader only

  CHECK_THROWS_AS(Writer<respgate_v1_Command>(all, qos::command_writer().get()), std::logic_error);
}

TEST_CASE("an unsecured participant is reported as such and refused when security is required",
          "[ipc][dds][security]") {
  use_isolated_loopback();
  Participant p(Partition::room("room1"), kDomainUnsecuredState);
  const SecurityState st = security_state(p);
  CHECK_FALSE(st.secured);
  CHECK(st.subject.empty());
  CHECK(describe(st, p.partition()).find("UNSECURED") != std::string::npos);
  CHECK(judge_security(st, false, false) == SecurityVerdict::kUnsecuredNotRequired);
  CHECK(judge_security(st, true, true) == SecurityVerdict::kUnsecuredDevelopment);
  CHECK(judge_security(st, true, false) == SecurityVerdict::kRefused);
  const std::string refusal = security_message(SecurityVerdict::kRefused, st, p.partition(), "--dev");
  CHECK(refusal.find("refusing to start") != std::string::npos);
  CHECK(refusal.find("--dev") != std::string::npos);
  SecurityState secured;
  secured.secured = true;
  CHECK(judge_security(secured, true, false) == SecurityVerdict::kSecured);
}

TEST_CASE("the subject comes from the permissions document", "[ipc][security]") {
  CHECK(subject_from_permissions("x<grant><subject_name>CN=a,O=b</subject_name></grant>") == "CN=a,O=b");
  CHECK(subject_from_permissions("no subject here").empty());
  CHECK(subject_from_permissions("<subject_name>unterminated").empty());
}
