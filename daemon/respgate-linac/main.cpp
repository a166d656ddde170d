// respgate-linac: the LINAC side of the gate. Subscribes to one room's decisions and holds a
// beam permit (core/beam_permit.hpp): on only while the newest decision enables the beam, is
// younger than the deadline and its writer is alive. Every transition is logged with its
// timestamps and how late it came; the permit goes to an InterlockOutput (a log for now).
//   respgate-linac [--room ID] [--deadline-ms MS] [--duration S] [--require-security [--development-setup]]
// --require-security (the systemd unit): refuse to run without DDS Security, exit 77
// (ipc::kExitUnsecured), unless --development-setup says explicitly that this is a bench.
#include <csignal>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "core/beam_permit.hpp"
#include "interlock_output.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/security.hpp"
#include "ipc/topics.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace respgate;
  CLI::App app{"respgate-linac: the LINAC's beam permit from respgated's decisions"};
  std::string room = "room1";
  double deadline_ms = 150.0, duration_s = 0.0;
  app.add_option("--room", room, "treatment room (DDS key room_id)")->capture_default_str();
  app.add_option("--deadline-ms", deadline_ms, "a decision older than this holds (default: three 20 Hz frame periods)")
      ->check(CLI::Range(10.0, 2000.0))
      ->capture_default_str();
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until SIGINT/SIGTERM)")->check(CLI::NonNegativeNumber);
  bool require_security = false, development_setup = false;
  app.add_flag("--require-security", require_security, "refuse to run without DDS Security (exit 77)");
  app.add_flag("--development-setup", development_setup,
               "with --require-security: run unsecured all the same, on a development bench (never beside a patient)");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  try {
    ipc::Participant participant(ipc::Partition::room(room));
    const ipc::SecurityState security = ipc::security_state(participant);
    const ipc::SecurityVerdict verdict = ipc::judge_security(security, require_security, development_setup);
    const std::string security_line =
        ipc::security_message(verdict, security, participant.partition(), "--development-setup");
    if (verdict == ipc::SecurityVerdict::kRefused) {
      std::fprintf(stderr, "respgate-linac: %s\n", security_line.c_str());
      return ipc::kExitUnsecured;
    }
    std::printf("respgate-linac: %s\n", security_line.c_str());
    const auto qos = ipc::qos::decision_monitor_reader();
    ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());
    BeamPermit permit(PermitConfig{static_cast<std::int64_t>(deadline_ms * 1e6)});
    LogInterlockOutput output;
    std::printf("respgate-linac: room %s, deadline %.0f ms; permit OFF until a fresh enabling decision\n", room.c_str(),
                deadline_ms);
    std::fflush(stdout);
    const std::int64_t start = monotonic_ns();
    output.set(false, start, "reason=\"start\"");
    while (!g_stop && (duration_s <= 0 || static_cast<double>(monotonic_ns() - start) * 1e-9 < duration_s)) {
      decisions.take_each(std::chrono::milliseconds(5), [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t& info) {
        if (ipc::bounded_view(d.room_id) != room) return;
        permit.on_decision({info.publication_handle, d.decision_seq, d.beam_enable, d.hold_reasons, monotonic_ns()});
      });
      const dds_liveliness_changed_status_t live = decisions.liveliness_changed();
      if (live.alive_count_change != 0 || live.not_alive_count_change != 0 || live.alive_count == 0)
        permit.on_writer_alive(live.last_publication_handle, live.alive_count > 0);
      const std::int64_t now = monotonic_ns();
      const PermitOffReason why = permit.off_reason(now);
      char text[200];
      std::snprintf(text, sizeof text, "reason=\"%s\" decision_seq=%llu decision_age_ms=%.1f", describe(why),
                    static_cast<unsigned long long>(permit.newest_seq()),
                    permit.newest_received_ns() ? static_cast<double>(now - permit.newest_received_ns()) * 1e-6 : -1.0);
      output.set(why == PermitOffReason::kNone, now, text);
    }
    output.set(false, monotonic_ns(), "reason=\"stopping\"");
    std::printf("respgate-linac: %llu decisions refused (duplicate, out of order or conflicting)\n",
                static_cast<unsigned long long>(permit.rejected()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "respgate-linac: %s\n", e.what());
    return 2;
  }
  return 0;
}
