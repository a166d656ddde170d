// respgate-linac against the real respgated: the permit comes on with enabling decisions, and
// when respgated is killed with SIGKILL (no last word) the permit drops within the deadline
// and never comes back on.
#include <catch2/catch.hpp>

#include "daemon_process.hpp"
#include "linac_log.hpp"

using namespace respgate;

namespace {

using test::now_ns;

}  // namespace

TEST_CASE("respgate-linac: permit on with the gate, off within the deadline after SIGKILL of respgated") {
  constexpr double kDeadlineMs = 150.0;
  const int domain = 100 + static_cast<int>((getpid() + 61) % 100);
  const std::string env = "RESPGATE_DDS_DOMAIN=" + std::to_string(domain);
  const std::string config = test::temp_path("linac.toml");
  // A window wide enough that the beam stays on once the baseline is learnt.
  test::write_file(config,
                   "[daemon]\nroom_id = \"linac\"\n[limits]\nwindow_max_mm = 50.0\nwindow_max_width_mm = "
                   "60.0\n[gate]\nwindow_lower = -5.0\nwindow_upper = 50.0\n"
                   "required_regular_cycles = 1\noutlier_share = 3.0\nmax_amplitude_deviation = 1.0\n"
                   "max_period_deviation = 1.0\narm_at_start = true\n");
  test::ChildProcess linac(
      {test::binary_dir() + "/daemon/respgate-linac/respgate-linac", "--room", "linac", "--deadline-ms", "150"}, {env},
      test::temp_path("linac.log"));
  test::ChildProcess daemon({test::respgated_path(), "--config", config}, {env}, test::temp_path("linac-daemon.log"));
  REQUIRE(linac.started());
  REQUIRE(daemon.started());

  // Wait for the permit to be on.
  const std::int64_t start = now_ns();
  bool on = false;
  while (!on && now_ns() - start < 30'000'000'000) {
    const auto t = test::permit_transitions(linac.log());
    on = !t.empty() && t.back().on;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  INFO("linac log:\n" << linac.log() << "\ndaemon log:\n" << daemon.log());
  REQUIRE(on);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  REQUIRE(test::permit_transitions(linac.log()).back().on);  // still on: a steady permit

  const std::int64_t killed_ns = now_ns();
  daemon.signal(SIGKILL);
  daemon.wait_exit(std::chrono::seconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  linac.signal(SIGTERM);
  CHECK(linac.wait_exit(std::chrono::seconds(5)) == 0);

  const auto t = test::permit_transitions(linac.log());
  const test::PermitTransition* off = nullptr;
  bool on_after_kill = false;
  for (const auto& tr : t) {
    if (tr.mono_ns < killed_ns) continue;
    if (tr.on) on_after_kill = true;
    if (!tr.on && !off) off = &tr;
  }
  REQUIRE(off != nullptr);
  const double off_after_ms = static_cast<double>(off->mono_ns - killed_ns) * 1e-6;
  INFO("permit OFF " << off_after_ms << " ms after SIGKILL: " << off->line);
  CHECK(off_after_ms <= kDeadlineMs + 20.0);  // the deadline plus the client's 5 ms poll and scheduling
  CHECK_FALSE(on_after_kill);
  std::printf("linac: permit OFF %.1f ms after SIGKILL of respgated (deadline %.0f ms): %s\n", off_after_ms,
              kDeadlineMs, off->line.c_str());
}
