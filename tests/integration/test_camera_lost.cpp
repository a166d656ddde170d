// A camera that goes away while the daemon runs (the simulated phantom's sim.unplug_file:
// reads fail and reopening fails while the file exists, as with an unplugged USB camera):
//   - the beam holds within one frame timeout (no_fresh_frame, then camera_fault) and no
//     decision enables it until the camera is back;
//   - DaemonStatus says "degraded" and counts the reopen attempts (source_reopens); the log
//     says it once, not per frame;
//   - the systemd watchdog is fed while the daemon reopens, and no longer once the camera has
//     been lost for daemon.source_lost_restart_s (systemd's last resort);
//   - once the file is removed, the source is reopened, frames flow, camera_fault clears, the
//     pings resume, and the beam is enabled again (only on decisions on frames after the return).
// Prints the hold latency and the time to the first beam-on after the return.
#include <catch2/catch.hpp>

#include <cstdio>
#include <functional>
#include <vector>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "notify_socket.hpp"

using namespace respgate;

namespace {

using test::now_ns;

constexpr std::int64_t kPeriodNs = 50'000'000;
constexpr std::int64_t kFrameTimeoutNs = 75'000'000;  // daemon.frame_timeout_periods = 1.5
constexpr double kRestartS = 10.0;                    // daemon.source_lost_restart_s
constexpr double kUnpluggedS = kRestartS + 3.0;

struct Seen {
  respgate_v1_GatingDecision d;
  std::int64_t at_ns;
};

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("respgated: a lost camera holds, is reported and reopened; the beam comes back only with the camera") {
  const int domain = 100 + static_cast<int>((getpid() + 71) % 100);
  const std::string unplug = test::temp_path("camera-unplugged");
  std::remove(unplug.c_str());
  const std::string config = test::temp_path("camera-lost.toml");
  test::write_file(config, "[daemon]\nroom_id = \"cam\"\nsource_lost_restart_s = " + std::to_string(kRestartS) +
                               "\n[sim]\nabdomen_amplitude_mm = 10.0\nseed = 7\nunplug_file = \"" + unplug +
                               "\"\n[gate]\nwindow_lower = -1.0\nwindow_upper = 3.0\nrequired_regular_cycles = 2\n");
  test::NotifySocket notify(test::temp_path("notify-camera.sock"));
  REQUIRE(notify.ok());
  ipc::Participant participant(ipc::Partition::room("cam"), static_cast<dds_domainid_t>(domain));
  const auto dqos = ipc::qos::decision_reader(std::chrono::nanoseconds(kPeriodNs));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, dqos.get());
  const auto sqos = ipc::qos::status_reader();
  ipc::Reader<respgate_v1_DaemonStatus> status(participant, sqos.get());

  test::ChildProcess daemon(
      {test::respgated_path(), "--config", config, "--arm-at-start"},
      {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain), "NOTIFY_SOCKET=" + notify.path(), "WATCHDOG_USEC=400000"},
      test::temp_path("camera-lost.log"));
  REQUIRE(daemon.started());

  std::vector<Seen> seen;
  std::vector<test::Notification> notes;
  std::vector<std::pair<std::int64_t, respgate_v1_DaemonStatus>> statuses;
  const auto pump = [&](std::int64_t until_ns, const std::function<bool()>& done) {
    while (now_ns() < until_ns && !(done && done())) {
      decisions.take_each(std::chrono::milliseconds(10),
                          [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                            seen.push_back({d, now_ns()});
                          });
      status.take_each(std::chrono::nanoseconds(0), [&](const respgate_v1_DaemonStatus& s, const dds_sample_info_t&) {
        statuses.emplace_back(now_ns(), s);
      });
      notify.drain(notes);
    }
  };
  const auto beam_on_since = [&](std::int64_t t_ns) {
    for (const auto& s : seen)
      if (s.at_ns > t_ns && s.d.beam_enable) return true;
    return false;
  };

  // The gate learns and enables the beam.
  pump(now_ns() + 60'000'000'000, [&] { return beam_on_since(0); });
  REQUIRE(beam_on_since(0));
  pump(now_ns() + 1'000'000'000, nullptr);

  // Unplugged.
  std::FILE* f = std::fopen(unplug.c_str(), "w");
  REQUIRE(f);
  std::fclose(f);
  const std::int64_t unplug_ns = now_ns();
  const std::size_t at_unplug = seen.size();
  pump(unplug_ns + static_cast<std::int64_t>(kUnpluggedS * 1e9), nullptr);
  std::remove(unplug.c_str());
  const std::int64_t replug_ns = now_ns();
  const std::size_t at_replug = seen.size();
  // Back: frames, then the gate enables again.
  pump(replug_ns + 60'000'000'000, [&] { return beam_on_since(replug_ns); });
  pump(now_ns() + 1'500'000'000, nullptr);
  daemon.signal(SIGTERM);
  const int exit_code = daemon.wait_exit(std::chrono::seconds(10));
  notify.drain(notes);
  const std::string log = daemon.log();
  INFO("daemon log:\n" << log);
  CHECK(exit_code == 0);

  // The last decision on a frame before the unplug, and the first one without a frame after
  // it (daemon's times: processing decides no_fresh_frame once the frame timeout has passed
  // since it finished the last frame).
  std::size_t last_framed = at_unplug;
  for (std::size_t i = at_unplug; i < at_replug; ++i)
    if ((seen[i].d.hold_reasons & kHoldNoFreshFrame) == 0) last_framed = i;
  REQUIRE(last_framed < at_replug);
  const std::uint64_t last_seq_before = seen[last_framed].d.frame_seq;
  const std::int64_t last_capture_ns = seen[last_framed].d.capture_ns, last_framed_ns = seen[last_framed].d.decision_ns;
  std::int64_t first_hold_ns = 0;
  bool camera_fault_seen = false, beam_on_while_lost = false;
  for (std::size_t i = last_framed + 1; i < at_replug; ++i) {
    const auto& d = seen[i].d;
    if (!first_hold_ns && (d.hold_reasons & kHoldNoFreshFrame)) first_hold_ns = d.decision_ns;
    if (d.hold_reasons & kHoldCameraFault) camera_fault_seen = true;
    if (d.beam_enable) beam_on_while_lost = true;
  }
  REQUIRE(first_hold_ns != 0);
  const double hold_after_ms = static_cast<double>(first_hold_ns - last_framed_ns) * 1e-6;
  std::printf(
      "camera unplugged: the first HOLD without a frame came %.1f ms after the last decision on a frame "
      "(%.1f ms after that frame's capture; frame timeout %.0f ms)\n",
      hold_after_ms, static_cast<double>(first_hold_ns - last_capture_ns) * 1e-6,
      static_cast<double>(kFrameTimeoutNs) * 1e-6);
  // The frame timeout, plus a frame period of slack for the processing thread's wake-up on a
  // loaded host.
  CHECK(hold_after_ms <= static_cast<double>(kFrameTimeoutNs + kPeriodNs) * 1e-6);
  CHECK(camera_fault_seen);
  CHECK_FALSE(beam_on_while_lost);

  // Back: decisions on new frames, camera_fault gone, and the beam only on those.
  std::int64_t back_ns = 0, beam_back_ns = 0;
  bool beam_on_without_frame = false;
  for (std::size_t i = at_replug; i < seen.size(); ++i) {
    const auto& d = seen[i].d;
    const bool framed = (d.hold_reasons & kHoldNoFreshFrame) == 0 && d.frame_seq > last_seq_before;
    if (framed && !back_ns && (d.hold_reasons & kHoldCameraFault) == 0) back_ns = seen[i].at_ns;
    if (d.beam_enable && !back_ns) beam_on_without_frame = true;
    if (d.beam_enable && !beam_back_ns) beam_back_ns = seen[i].at_ns;
  }
  REQUIRE(back_ns != 0);
  REQUIRE(beam_back_ns != 0);
  CHECK_FALSE(beam_on_without_frame);
  std::printf("camera back: frames %.2f s after the unplug file was removed, beam on again %.1f s after that\n",
              static_cast<double>(back_ns - replug_ns) * 1e-9, static_cast<double>(beam_back_ns - back_ns) * 1e-9);
  CHECK(back_ns - replug_ns < 3'000'000'000);  // the reopen backoff is at most 2 s

  // DaemonStatus: degraded while lost, reopen attempts counted, running again after.
  bool degraded = false, running_after = false;
  std::uint64_t reopens_lost = 0, reopens_end = 0;
  for (const auto& [at, s] : statuses) {
    if (at > unplug_ns + 1'500'000'000 && at < replug_ns && ipc::bounded_view(s.state) == "degraded") degraded = true;
    if (at < replug_ns) reopens_lost = s.source_reopens;
    if (at > back_ns + 1'500'000'000 && ipc::bounded_view(s.state) == "running") running_after = true;
    reopens_end = s.source_reopens;
  }
  INFO(reopens_lost << " reopen attempts while unplugged, " << reopens_end << " in all");
  CHECK(degraded);
  CHECK(running_after);
  // At once, then after 0.1, 0.2, 0.4, 0.8, 1.6 and every 2 s: about 10 in 13 s.
  CHECK(reopens_lost >= 5);
  CHECK(reopens_end > reopens_lost);

  // Reported once, not per frame (the once-a-minute reminder is beyond this test).
  CHECK(count_of(log, "holding the beam (camera_fault), reopening the source") == 1);
  CHECK(count_of(log, "camera: frames again") == 1);
  CHECK(count_of(log, "daemon.source_lost_restart_s") == 1);

  // The watchdog: fed while reopening, not after source_lost_restart_s, fed again once back.
  const std::vector<std::int64_t> pings = test::watchdog_pings(notes);
  const auto restart_ns = static_cast<std::int64_t>(kRestartS * 1e9);
  const std::int64_t lost_ns = last_capture_ns;
  const int reopening = test::pings_between(pings, unplug_ns + 1'000'000'000, lost_ns + restart_ns - 500'000'000);
  const int given_up = test::pings_between(pings, lost_ns + restart_ns + 300'000'000, replug_ns);
  const int back = test::pings_between(pings, back_ns + 500'000'000, back_ns + 2'000'000'000);
  INFO("pings: " << reopening << " while reopening, " << given_up << " after source_lost_restart_s, " << back
                 << " once back");
  CHECK(reopening >= 20);
  CHECK(given_up == 0);
  CHECK(back >= 3);
}
