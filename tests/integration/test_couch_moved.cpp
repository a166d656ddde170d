// The couch re-check of respgated, off the real-time path: when the couch (with the patient)
// goes down, decisions carry couch_moved within a few re-check periods, and the beam stays
// held from then on.
#include <catch2/catch.hpp>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"

using namespace respgate;

TEST_CASE("respgated holds with couch_moved when the couch goes down mid-session") {
  const int domain = 100 + static_cast<int>((getpid() + 83) % 100);
  const std::string config = test::temp_path("couch.toml");
  test::write_file(config,
                   "[daemon]\nroom_id = \"couch\"\ncouch_check_period_s = 1.0\n"
                   "[sim]\ncouch_shift_after_s = 8.0\ncouch_shift_mm = 15.0\n"
                   "[gate]\narm_at_start = true\n");
  ipc::Participant participant(ipc::Partition::room("couch"), static_cast<dds_domainid_t>(domain));
  const auto qos = ipc::qos::decision_reader(std::chrono::milliseconds(50));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());
  test::ChildProcess daemon({test::respgated_path(), "--config", config},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("couch.log"));
  REQUIRE(daemon.started());

  std::uint64_t first_moved_seq = 0, moved_before_shift = 0, enabled_after_moved = 0, frames = 0;
  const auto shift_seq = static_cast<std::uint64_t>(8.0 * 20.0) + 1;
  timespec start{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  for (;;) {
    decisions.take_each(std::chrono::milliseconds(50),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                          if (d.hold_reasons & kHoldNoFreshFrame) return;
                          ++frames;
                          const bool moved = (d.hold_reasons & kHoldCouchMoved) != 0;
                          if (moved && d.frame_seq < shift_seq) ++moved_before_shift;
                          if (moved && !first_moved_seq) first_moved_seq = d.frame_seq;
                          if (first_moved_seq && d.beam_enable) ++enabled_after_moved;
                        });
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (now.tv_sec - start.tv_sec > 16) break;
  }
  daemon.signal(SIGTERM);
  CHECK(daemon.wait_exit(std::chrono::seconds(10)) == 0);
  INFO("daemon log:\n" << daemon.log());
  REQUIRE(frames > 200);
  CHECK(moved_before_shift == 0);
  REQUIRE(first_moved_seq != 0);
  const double after_s = static_cast<double>(first_moved_seq - shift_seq) / 20.0;
  INFO("couch_moved " << after_s << " s after the shift");
  CHECK(after_s >= 0.0);
  CHECK(after_s < 3.0);  // re-check every second, plus the detection itself
  CHECK(enabled_after_moved == 0);
  CHECK(daemon.log().find("couch re-check: couch moved") != std::string::npos);
  std::printf("couch: couch_moved %.2f s after the couch went down 15 mm (re-check every 1 s)\n", after_s);
}
