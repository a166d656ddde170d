// respgatectl status [--timeout S] [--json]: the newest DaemonStatus of the room, every field,
// as text or as one JSON object (json_output.hpp). Exit status: 0 printed, 2 no daemon of the
// room answered within the timeout.
// DaemonStatus is transient-local, so a running daemon's last status arrives as soon as
// discovery has matched us (typically well under a second on one host).
#include "command.hpp"
#include "dds_participant.hpp"
#include "json_output.hpp"
#include "text.hpp"

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"

#include "daemon/common/exit_codes.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

namespace respgate::ctl {

namespace {

struct StatusOptions {
  double timeout_s = 3.0;
  bool json = false;
};

void print_status(const respgate_v1_DaemonStatus& s) {
  using ipc::bounded_view;
  const auto str = [](std::string_view v) { return std::string(v); };
  const double age_s = static_cast<double>(monotonic_now_ns() - s.status_ns) * 1e-9;
  std::printf("respgated status for room %s\n", str(bounded_view(s.room_id)).c_str());
  std::printf("  state                %s\n", str(bounded_view(s.state)).c_str());
  std::printf("  armed                %s\n", s.armed ? "yes" : "no");
  std::printf("  hold reasons         %s\n", format_hold_reasons(s.hold_reasons).c_str());
  std::printf("  gate mode            %s\n", str(bounded_view(s.gate_mode)).c_str());
  if (bounded_view(s.gate_mode) == "breath_hold")
    std::printf("  breath holds         %u settled, last %.1f s, ended holds total %.1f s\n", s.breath_holds,
                static_cast<double>(s.last_hold_s), static_cast<double>(s.breath_hold_total_s));
  std::printf("  source               %s\n", str(bounded_view(s.source)).c_str());
  std::printf("  version              %s\n", str(bounded_view(s.version)).c_str());
  std::printf("  wire version         %u%s\n", static_cast<unsigned>(s.wire_version),
              s.wire_version == respgate_v1_WIRE_VERSION ? "" : "  (this respgatectl speaks 1)");
  std::printf("  status time (UTC)    %s\n", format_utc(s.status_utc_ns).c_str());
  // Monotonic times compare only on the daemon's host; elsewhere this age is meaningless.
  std::printf("  status time (mono)   %.3f s  (%.1f s ago if on this host)\n", static_cast<double>(s.status_ns) * 1e-9,
              age_s);
  std::printf("  frame rate           %.2f Hz\n", s.frame_rate_hz);
  std::printf("  frames received      %llu\n", static_cast<unsigned long long>(s.frames_received));
  std::printf("  frames dropped       %llu\n", static_cast<unsigned long long>(s.frames_dropped));
  std::printf("  source reopens       %llu\n", static_cast<unsigned long long>(s.source_reopens));
  std::printf("  decisions published  %llu\n", static_cast<unsigned long long>(s.decisions_published));
  std::printf("  samples dropped      %llu\n", static_cast<unsigned long long>(s.samples_dropped));
  std::printf("  processing p50       %.0f us\n", static_cast<double>(s.processing_p50_us));
  std::printf("  processing max       %.0f us\n", static_cast<double>(s.processing_max_us));
  std::printf("  capture->publish p99 %.0f us (last minute)\n", static_cast<double>(s.capture_to_publish_p99_us));
  std::printf("  real-time scheduling %s\n", s.realtime_scheduling ? "yes (SCHED_FIFO)" : "no");
  std::printf("  DDS Security         %s\n", s.secured ? "yes" : "NO (unsecured participant)");
  // Session recording.
  std::printf("  recording            %s\n", str(bounded_view(s.recording)).c_str());
  std::printf("  recording file       %s\n", str(bounded_view(s.recording_file)).c_str());
  std::printf("  recorded bytes       %llu\n", static_cast<unsigned long long>(s.recording_bytes));
  std::printf("  frames not recorded  %llu\n", static_cast<unsigned long long>(s.frames_not_recorded));
  std::printf("  decisions not recorded %llu\n", static_cast<unsigned long long>(s.decisions_not_recorded));
}

int run_status(const StatusOptions& options, const GlobalOptions& globals) {
  ipc::Participant participant = open_participant(globals);
  ipc::Reader<respgate_v1_DaemonStatus> reader(participant, ipc::qos::status_reader().get());

  const auto timeout =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(options.timeout_s));
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::optional<respgate_v1_DaemonStatus> newest;
  for (;;) {
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds::zero()) break;
    reader.take_each(left, [&](const respgate_v1_DaemonStatus& s, const dds_sample_info_t&) {
      if (ipc::bounded_view(s.room_id) != globals.room) return;
      if (!newest || s.status_ns >= newest->status_ns) newest = s;
    });
    if (newest) break;  // keep-last 1 transient-local: the first one is the newest
  }
  if (!newest) {
    std::fprintf(stderr, "no respgated answered for room %s within %g s\n", globals.room.c_str(), options.timeout_s);
    return exit_code::kNoAnswer;
  }
  if (options.json)
    std::printf("%s\n", status_json(*newest).dump().c_str());
  else
    print_status(*newest);
  return exit_code::kSuccess;
}

}  // namespace

Command add_status_command(CLI::App& parent) {
  auto options = std::make_shared<StatusOptions>();
  CLI::App* app = parent.add_subcommand("status", "print the daemon's newest status and exit");
  app->add_option("--timeout", options->timeout_s, "seconds to wait for the daemon's status")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::Positive)
      ->capture_default_str();
  app->add_flag("--json", options->json, "print the status as one JSON object (fields: docs/tools.md)");
  return {app, [options](const GlobalOptions& globals) { return run_status(*options, globals); }};
}

}  // namespace respgate::ctl
