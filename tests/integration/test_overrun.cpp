// processing_overrun: a camera faster than the pipeline can follow. Frames decided late (or
// with frames queued behind them) hold the beam with their own reason; dropped frames are
// counted, and the beam never comes on with the overrun bit set.
#include <catch2/catch.hpp>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"

using namespace respgate;

TEST_CASE("respgated holds with processing_overrun when frames come faster than it can process them") {
  const int domain = 100 + static_cast<int>((getpid() + 19) % 100);
  const std::string config = test::temp_path("overrun.toml");
  // 640x480 at 100 Hz: processing a frame takes longer than its 10 ms period (at 80 Hz the
  // faster pipeline kept up; at 1024x768 so few frames are decided that the test starves).
  test::write_file(config,
                   "[daemon]\nroom_id = \"overrun\"\n[sim]\nwidth = 640\nheight = 480\nframe_rate_hz = 100.0\n"
                   "[gate]\narm_at_start = true\n");
  ipc::Participant participant(ipc::Partition::room("overrun"), static_cast<dds_domainid_t>(domain));
  // The monitor's QoS with a deep history: the late frames arrive in a burst, which keep-last 1
  // would merge into its last decision (seen on a loaded host: no late frame counted).
  auto qos = ipc::qos::decision_monitor_reader();
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 256);
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());
  test::ChildProcess daemon({test::respgated_path(), "--config", config},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("overrun.log"));
  REQUIRE(daemon.started());
  std::uint64_t overrun = 0, total = 0, enabled_with_overrun = 0;
  const std::int64_t start = test::now_ns();
  while (test::now_ns() - start < 8'000'000'000) {
    decisions.take_each(std::chrono::milliseconds(50),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                          ++total;
                          if (d.hold_reasons & kHoldOverrun) {
                            ++overrun;
                            if (d.beam_enable) ++enabled_with_overrun;
                          }
                        });
  }
  daemon.signal(SIGTERM);
  CHECK(daemon.wait_exit(std::chrono::seconds(10)) == 0);
  const std::string log = daemon.log();
  INFO("daemon log:\n" << log);
  INFO(overrun << " of " << total << " decisions held with processing_overrun");
  REQUIRE(total > 50);
  CHECK(overrun > total / 4);
  CHECK(enabled_with_overrun == 0);
  CHECK(log.find("frames decided late (processing_overrun)") != std::string::npos);
}

TEST_CASE("processing_overrun is released once processing has caught up") {
  // The camera driver blocks for 0.5 s once; the frames that were due meanwhile then arrive in
  // a burst, late: those hold with processing_overrun, and the frames after them do not. (The
  // camera counts as lost only after 2 s here: a reopen would restart its stream, no burst.)
  const int domain = 100 + static_cast<int>((getpid() + 23) % 100);
  const std::string config = test::temp_path("overrun2.toml");
  test::write_file(config,
                   "[daemon]\nroom_id = \"overrun2\"\nsource_lost_after_ms = 2000\n[sim]\nhang_after_s = "
                   "5.0\nhang_duration_s = 0.5\n"
                   "[gate]\narm_at_start = true\n");
  ipc::Participant participant(ipc::Partition::room("overrun2"), static_cast<dds_domainid_t>(domain));
  // The monitor's QoS with a deep history: the late frames arrive in a burst, which keep-last 1
  // would merge into its last decision (seen on a loaded host: no late frame counted).
  auto qos = ipc::qos::decision_monitor_reader();
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 256);
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());
  test::ChildProcess daemon({test::respgated_path(), "--config", config},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("overrun2.log"));
  REQUIRE(daemon.started());
  std::uint64_t first_late = 0, last_late = 0, last_seq = 0;
  const std::int64_t start = test::now_ns();
  while (test::now_ns() - start < 11'000'000'000) {  // start-up takes ~2 s (the duplicate-daemon check)
    decisions.take_each(
        std::chrono::milliseconds(50), [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
          if (d.hold_reasons & kHoldNoFreshFrame) return;
          last_seq = d.frame_seq;
          if (d.frame_seq > 100 && (d.hold_reasons & kHoldOverrun)) {  // after the hang at 5 s (frame 101)
            if (!first_late) first_late = d.frame_seq;
            last_late = d.frame_seq;
          }
        });
  }
  daemon.signal(SIGTERM);
  CHECK(daemon.wait_exit(std::chrono::seconds(10)) == 0);
  INFO("late frames " << first_late << " .. " << last_late << ", last frame " << last_seq << "\n" << daemon.log());
  REQUIRE(first_late != 0);
  CHECK(last_late - first_late < 20);  // the burst only
  CHECK(last_seq > last_late + 40);    // and two seconds of frames decided in time after it
}
