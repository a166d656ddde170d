// ipc/ pieces that need no communication: bounded strings, errors, domain selection, QoS.
#include "ipc/dds_error.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/topics.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <string>

using namespace respgate::ipc;

TEST_CASE("copy_bounded truncates and always terminates", "[ipc]") {
  char dst[8];
  copy_bounded(dst, "room1");
  CHECK(std::string(dst) == "room1");
  copy_bounded(dst, "a_much_longer_room_id");
  CHECK(std::string(dst) == "a_much_");  // N-1 characters
  CHECK(dst[7] == '\0');
  copy_bounded(dst, "");
  CHECK(std::string(dst).empty());
}

TEST_CASE("bounded_view stops at the NUL or at the bound", "[ipc]") {
  char text[4] = {'a', 'b', '\0', 'x'};
  CHECK(bounded_view(text) == "ab");
  char full[4] = {'w', 'x', 'y', 'z'};  // no NUL, as a foreign writer might send
  CHECK(bounded_view(full) == "wxyz");
}

TEST_CASE("topic traits carry the IDL's topic names", "[ipc]") {
  CHECK(std::string(TopicTraits<respgate_v1_RespiratorySample>::name()) == "respgate_v1_RespiratorySample");
  CHECK(std::string(TopicTraits<respgate_v1_GatingDecision>::name()) == "respgate_v1_GatingDecision");
  CHECK(std::string(TopicTraits<respgate_v1_DaemonStatus>::name()) == "respgate_v1_DaemonStatus");
  CHECK(TopicTraits<respgate_v1_GatingDecision>::descriptor() == &respgate_v1_GatingDecision_desc);
}

TEST_CASE("DdsError names the call and the return code", "[ipc]") {
  try {
    check(DDS_RETCODE_BAD_PARAMETER, "dds_create_writer");
    FAIL("check did not throw");
  } catch (const DdsError& e) {
    const std::string what = e.what();
    CHECK(what.find("dds_create_writer") != std::string::npos);
    CHECK(what.find(dds_strretcode(DDS_RETCODE_BAD_PARAMETER)) != std::string::npos);
    CHECK(e.code() == DDS_RETCODE_BAD_PARAMETER);
  }
  CHECK(check(5, "dds_take") == 5);
}

TEST_CASE("RESPGATE_DDS_DOMAIN selects the default domain", "[ipc]") {
  ::unsetenv("RESPGATE_DDS_DOMAIN");
  CHECK(domain_from_env() == DDS_DOMAIN_DEFAULT);
  ::setenv("RESPGATE_DDS_DOMAIN", "42", 1);
  CHECK(domain_from_env() == 42u);
  ::setenv("RESPGATE_DDS_DOMAIN", "42x", 1);
  CHECK_THROWS_AS(domain_from_env(), std::invalid_argument);
  ::setenv("RESPGATE_DDS_DOMAIN", "231", 1);
  CHECK_THROWS_AS(domain_from_env(), std::invalid_argument);
  ::unsetenv("RESPGATE_DDS_DOMAIN");
}

TEST_CASE("decision QoS rejects a non-positive frame period", "[ipc]") {
  CHECK_THROWS_AS(qos::decision_writer(std::chrono::nanoseconds(0)), std::invalid_argument);
  CHECK_THROWS_AS(qos::decision_reader(std::chrono::milliseconds(-1)), std::invalid_argument);
  CHECK(qos::decision_writer(std::chrono::milliseconds(50)) != nullptr);
}

TEST_CASE("decision QoS: deadline 2 and liveliness lease 3 frame periods", "[ipc]") {
  const auto q = qos::decision_writer(std::chrono::milliseconds(50));
  dds_duration_t deadline_ns = 0;
  REQUIRE(dds_qget_deadline(q.get(), &deadline_ns));
  CHECK(deadline_ns == DDS_MSECS(100));
  dds_liveliness_kind_t kind{};
  dds_duration_t lease_ns = 0;
  REQUIRE(dds_qget_liveliness(q.get(), &kind, &lease_ns));
  CHECK(kind == DDS_LIVELINESS_MANUAL_BY_TOPIC);
  CHECK(lease_ns == DDS_MSECS(150));
  dds_durability_kind_t durability{};
  REQUIRE(dds_qget_durability(q.get(), &durability));
  CHECK(durability == DDS_DURABILITY_TRANSIENT_LOCAL);
}
