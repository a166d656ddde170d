// respgatectl's operator commands: each sends one Command to the room's
// respgated and waits for its CommandAck; disarm goes on the Disarm topic (idl/respgate.idl:
// no flood of commands can hold it up).
//   arm | disarm | set-window LOWER UPPER | set-phase-window LOWER UPPER |
//   set-surrogate REGION [--quantity displacement_mm|volume_ml] | reset-baseline |
//   set-breath-hold-window LOWER UPPER | set-breath-hold-reference
//   options of each: --issuer NAME (default respgatectl@<hostname>:<pid>), --timeout S (3)
// Prints "accepted" (and the daemon's state after it) or "refused: <reason>".
// Exit codes: 0 accepted, 1 refused, 2 no answer ("no respgated answered for room X").
#include "command.hpp"
#include "dds_participant.hpp"
#include "text.hpp"

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

#include "daemon/common/exit_codes.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

namespace respgate::ctl {

namespace {

constexpr int kExitAccepted = exit_code::kSuccess;
constexpr int kExitRefused = exit_code::kRefused;
constexpr int kExitNoAnswer = exit_code::kNoAnswer;

struct CommandOptions {
  std::string issuer;  // empty: respgatectl@<hostname>:<pid>
  double timeout_s = 3.0;
  // the command's arguments
  double lower = 0.0, upper = 0.0;
  std::string region;
  std::string quantity = "displacement_mm";
};

std::string default_issuer() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "unknown");
  return strf("respgatectl@%s:%d", host, static_cast<int>(getpid()));
}

// Unique per issuer: the issuer names this process, and the wall clock in ns does not repeat
// within it (one command per run).
std::uint64_t time_based_id() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

// A disarm as the Disarm topic's sample.
respgate_v1_Disarm as_disarm(const respgate_v1_Command& c) {
  respgate_v1_Disarm d{};
  ipc::copy_bounded(d.room_id, ipc::bounded_view(c.room_id));
  ipc::copy_bounded(d.issuer, ipc::bounded_view(c.issuer));
  d.command_id = c.command_id;
  return d;
}

int send_command(const char* kind, const CommandOptions& options, const GlobalOptions& globals) {
  ipc::Participant participant = open_participant(globals);
  const bool disarm = std::string_view(kind) == "disarm";
  std::optional<ipc::Writer<respgate_v1_Command>> writer;
  std::optional<ipc::Writer<respgate_v1_Disarm>> disarm_writer;
  if (disarm)
    disarm_writer.emplace(participant, ipc::qos::disarm_writer().get());
  else
    writer.emplace(participant, ipc::qos::command_writer().get());
  const auto matched = [&] {
    return disarm ? disarm_writer->matched_subscriptions() : writer->matched_subscriptions();
  };
  ipc::Reader<respgate_v1_CommandAck> acks(participant, ipc::qos::command_ack_reader().get());

  respgate_v1_Command c{};
  ipc::copy_bounded(c.room_id, globals.room);
  ipc::copy_bounded(c.issuer, options.issuer.empty() ? default_issuer() : options.issuer);
  c.command_id = time_based_id();
  ipc::copy_bounded(c.kind, kind);
  c.lower = options.lower;
  c.upper = options.upper;
  ipc::copy_bounded(c.region, options.region);
  ipc::copy_bounded(c.quantity, options.quantity);

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                               std::chrono::duration<double>(options.timeout_s));
  const auto no_answer = [&] {
    std::fprintf(stderr, "no respgated answered for room %s within %g s\n", globals.room.c_str(), options.timeout_s);
    return kExitNoAnswer;
  };
  // Both topics are volatile: write only once a daemon's command reader and ack writer are
  // matched, or the command (or its answer) goes nowhere.
  while (matched() == 0 || acks.matched_publications() == 0) {
    if (std::chrono::steady_clock::now() >= deadline) return no_answer();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (disarm)
    disarm_writer->write(as_disarm(c));
  else
    writer->write(c);

  std::optional<respgate_v1_CommandAck> ack;
  while (!ack) {
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds::zero()) break;
    acks.take_each(std::chrono::duration_cast<std::chrono::nanoseconds>(left),
                   [&](const respgate_v1_CommandAck& a, const dds_sample_info_t&) {
                     if (ipc::bounded_view(a.room_id) == ipc::bounded_view(c.room_id) &&
                         ipc::bounded_view(a.issuer) == ipc::bounded_view(c.issuer) && a.command_id == c.command_id)
                       ack = a;
                   });
  }
  if (!ack) return no_answer();
  if (!ack->accepted) {
    std::printf("refused: %s\n", std::string(ipc::bounded_view(ack->reason)).c_str());
    return kExitRefused;
  }
  std::printf("accepted\n");
  std::printf("  armed %s, %s gating, window [%g, %g], phase window [%g, %g], surrogate %s.%s\n",
              ack->armed ? "yes" : "no", std::string(ipc::bounded_view(ack->mode)).c_str(), ack->window_lower,
              ack->window_upper, ack->phase_lower, ack->phase_upper,
              std::string(ipc::bounded_view(ack->gating_region)).c_str(),
              std::string(ipc::bounded_view(ack->gating_quantity)).c_str());
  std::printf("  breath-hold band [%g, %g]%s\n", ack->breath_hold_lower, ack->breath_hold_upper,
              ack->breath_hold_reference_pending ? ", waiting for the reference hold" : "");
  return kExitAccepted;
}

// One subcommand: its name, help, wire kind; add_arguments adds its positional arguments.
template <class AddArguments>
Command add_command(CLI::App& parent, const char* name, const char* help, const char* kind,
                    AddArguments add_arguments) {
  auto options = std::make_shared<CommandOptions>();
  CLI::App* app = parent.add_subcommand(name, help);
  app->add_option("--issuer", options->issuer, "issuer name (default: respgatectl@<hostname>:<pid>)");
  app->add_option("--timeout", options->timeout_s, "seconds to wait for the daemon's answer")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::Positive)
      ->capture_default_str();
  add_arguments(*app, *options);
  return {app, [options, kind](const GlobalOptions& globals) { return send_command(kind, *options, globals); }};
}

void no_arguments(CLI::App&, CommandOptions&) {}

void window_arguments(CLI::App& app, CommandOptions& o) {
  app.add_option("LOWER", o.lower, "lower edge")->required()->check(respgate::cli::Finite);
  app.add_option("UPPER", o.upper, "upper edge")->required()->check(respgate::cli::Finite);  // "-1" parses as a number
}

}  // namespace

Command add_arm_command(CLI::App& parent) {
  return add_command(parent, "arm", "arm the gate (the beam may be enabled by the gate's decisions)", "arm",
                     no_arguments);
}

Command add_disarm_command(CLI::App& parent) {
  return add_command(parent, "disarm", "disarm the gate: HOLD (not_armed) from the next decision", "disarm",
                     no_arguments);
}

Command add_set_window_command(CLI::App& parent) {
  return add_command(
      parent, "set-window",
      "amplitude gating with this window, relative to the baseline (only while disarmed, within the clinical limits)",
      "set_amplitude_window", window_arguments);
}

Command add_set_phase_window_command(CLI::App& parent) {
  return add_command(
      parent, "set-phase-window",
      "phase gating with this window, 0..1 (0 = end of inhale; only while disarmed, within the clinical limits)",
      "set_phase_window", window_arguments);
}

Command add_set_surrogate_command(CLI::App& parent) {
  return add_command(parent, "set-surrogate",
                     "gate on this region's signal; the gate learns anew when armed again (only while disarmed)",
                     "set_surrogate", [](CLI::App& app, CommandOptions& o) {
                       app.add_option("REGION", o.region, "region name (e.g. thorax, abdomen)")->required();
                       app.add_option("--quantity", o.quantity, "displacement_mm or volume_ml")->capture_default_str();
                     });
}

Command add_reset_baseline_command(CLI::App& parent) {
  return add_command(
      parent, "reset-baseline",
      "the next end-exhale baseline becomes the reference (only while disarmed; the gate learns anew when armed again)",
      "reset_baseline", no_arguments);
}

Command add_set_breath_hold_window_command(CLI::App& parent) {
  return add_command(parent, "set-breath-hold-window",
                     "breath-hold gating with this band, relative to the free-breathing end-exhale baseline (only "
                     "while disarmed, within the clinical limits)",
                     "set_breath_hold_window", window_arguments);
}

Command add_set_breath_hold_reference_command(CLI::App& parent) {
  return add_command(parent, "set-breath-hold-reference",
                     "breath-hold gating: the next stable hold (or the current one) sets the band to its mean level "
                     "+- gate.breath_hold_reference_half_width (only while disarmed)",
                     "set_breath_hold_reference", no_arguments);
}

}  // namespace respgate::ctl
