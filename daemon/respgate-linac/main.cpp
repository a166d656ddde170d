// respgate-linac: the LINAC side of the gate. Subscribes to one room's decisions and holds a
// beam permit (core/gating/beam_permit.hpp): on only while the newest decision of the room's own
// daemon enables the beam, was made less than the deadline ago (by the wall clocks of both
// hosts, which must be synchronised: a delayed link holds), its writer is alive, no second
// writer speaks for the room, and after a silence only once the daemon's gate re-qualified.
// Liveliness is tracked per writer (liveliness_events.hpp). Every transition is logged with
// its timestamps and how late it came; the permit goes to an InterlockOutput (a log for now).
// Under systemd (Type=notify): READY once the reader is up, the watchdog fed only while this
// loop runs and the reader answers.
//   respgate-linac [--room ID] [--domain N] [--deadline-ms MS] [--clock-tolerance-ms MS] [--duration S]
//                  [--decision-log FILE] [--require-security [--development-setup]]
// --decision-log: every decision of the room received, accepted or not (decision_log.hpp).
// --require-security (the systemd unit): refuse to run without DDS Security, exit 77
// (exit_code::kUnsecured), unless --development-setup says explicitly that this is a bench.
// Exit status: daemon/common/exit_codes.hpp (docs/tools.md).
#include <sys/timex.h>

#include <csignal>
#include <cstdio>
#include <optional>
#include <string>

#include <systemd/sd-daemon.h>
#include <CLI/CLI.hpp>

#include "core/gating/beam_permit.hpp"
#include "daemon/common/cli_checks.hpp"
#include "daemon/common/dds_domain.hpp"
#include "daemon/common/exit_codes.hpp"
#include "daemon/common/tool_cli.hpp"
#include "decision_log.hpp"
#include "drivers/clock.hpp"
#include "interlock_output.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/security.hpp"
#include "ipc/topics.hpp"
#include "liveliness_events.hpp"

namespace {

static_assert(respgate::exit_code::kUnsecured == respgate::ipc::kExitUnsecured);

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Decision ages compare the daemon's wall clock with this host's: say whether the kernel
// considers this host's clock synchronised (by an NTP or PTP daemon), and its error bound.
void report_clock_synchronisation(double tolerance_ms) {
  timex tx{};
  const int state = adjtimex(&tx);
  if (state == -1 || state == TIME_ERROR || (tx.status & STA_UNSYNC) != 0)
    std::printf(
        "respgate-linac: this host's clock is NOT synchronised (adjtimex): decision ages are only as good as "
        "the clocks; decisions from more than %.0f ms in the future are refused, older ones hold\n",
        tolerance_ms);
  else
    std::printf("respgate-linac: this host's clock is synchronised, estimated error %.3f ms (adjtimex)\n",
                static_cast<double>(tx.esterror) * 1e-3);
}

// The longest deadline: AAPM TG-142 asks the gating chain's beam on/off timing to be within
// 100 ms; 300 ms leaves room for a slow frame rate (three periods at 10 Hz) and no more, since
// a lost daemon keeps the permit on for up to the deadline.
constexpr double kMaxDeadlineMs = 300.0;

const CLI::Validator kDeadlineRange(
    [](std::string& text) -> std::string {
      const double v = std::strtod(text.c_str(), nullptr);
      if (!(v > 0.0)) return "must be greater than 0 ms, got " + text;
      if (v > kMaxDeadlineMs)
        return "must be at most 300 ms (a lost daemon keeps the permit on for up to the deadline), got " + text;
      return {};
    },
    "(0, 300]");

// The systemd watchdog: pinged at half its interval, only from the loop (see the unit).
class Watchdog {
 public:
  Watchdog() {
    std::uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) > 0) interval_ns_ = static_cast<std::int64_t>(usec) * 1000 / 2;
  }
  void feed(std::int64_t now_ns) {
    if (interval_ns_ <= 0 || now_ns - last_ns_ < interval_ns_) return;
    sd_notify(0, "WATCHDOG=1");
    last_ns_ = now_ns;
  }

 private:
  std::int64_t interval_ns_ = 0;
  std::int64_t last_ns_ = 0;
};

// Not a transition line (it has no permit state): why the permit will wait for qualification.
void say_why_waiting(const respgate::BeamPermit& permit, std::uint64_t writer_before, std::uint64_t barrier_before) {
  if (permit.adopted_writer() != writer_before)
    std::printf("respgate-linac: writer %llx adopted at decision %llu; the beam waits for its gate's qualification\n",
                static_cast<unsigned long long>(permit.adopted_writer()),
                static_cast<unsigned long long>(permit.barrier_seq()));
  else if (permit.barrier_seq() != barrier_before)
    std::printf("respgate-linac: silence after decision %llu; the beam waits for the gate to re-qualify\n",
                static_cast<unsigned long long>(permit.barrier_seq()));
  else
    return;
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace respgate;
  CLI::App app{"respgate-linac: the LINAC's beam permit from respgated's decisions"};
  std::string room = "room1";
  double deadline_ms = 150.0, duration_s = 0.0;
  app.add_option("--room", room, "treatment room (DDS key room_id)")->capture_default_str();
  int domain = cli::kDomainNotGiven;
  app.add_option("--domain", domain, "DDS domain id (default: $RESPGATE_DDS_DOMAIN, else Cyclone's default domain)")
      ->check(cli::Finite)
      ->check(cli::InRange(0, 230));
  app.add_option("--deadline-ms", deadline_ms,
                 "a decision older than this holds, also the silence after which the gate must re-qualify "
                 "(default: three 20 Hz frame periods; at most 300)")
      ->check(cli::Finite)
      ->check(kDeadlineRange)
      ->capture_default_str();
  double clock_tolerance_ms = 20.0;
  app.add_option("--clock-tolerance-ms", clock_tolerance_ms,
                 "how far a decision may come from this host's future (the daemon's clock ahead) before it is refused")
      ->check(cli::Finite)
      ->check(cli::InRange(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until SIGINT/SIGTERM)")
      ->check(cli::Finite)
      ->check(cli::NonNegative);
  std::string decision_log_path;
  app.add_option("--decision-log", decision_log_path,
                 "append every decision of the room received, with its receive time and whether it was accepted, "
                 "to this file (an audit trail; written by a thread of its own)");
  bool require_security = false, development_setup = false;
  app.add_flag("--require-security", require_security, "refuse to run without DDS Security (exit 77)");
  app.add_flag("--development-setup", development_setup,
               "with --require-security: run unsecured all the same, on a development bench (never beside a patient)");
  cli::add_tool_conventions(app, "respgate-linac");
  if (const int exit_status = cli::parse_command_line(app, argc, argv); exit_status >= 0) return exit_status;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  cli::DomainChoice domain_choice;
  try {
    domain_choice = cli::choose_domain(domain, cli::kDomainNotGiven);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "respgate-linac: %s\n", e.what());
    return exit_code::kConfig;
  }
  try {
    ipc::Participant participant(ipc::Partition::room(room), domain_choice.domain);
    std::printf("respgate-linac: joined %s\n", cli::describe_domain(participant, domain_choice).c_str());
    const ipc::SecurityState security = ipc::security_state(participant);
    const ipc::SecurityVerdict verdict = ipc::judge_security(security, require_security, development_setup);
    const std::string security_line =
        ipc::security_message(verdict, security, participant.partition(), "--development-setup");
    if (verdict == ipc::SecurityVerdict::kRefused) {
      std::fprintf(stderr, "respgate-linac: %s\n", security_line.c_str());
      return exit_code::kUnsecured;
    }
    std::printf("respgate-linac: %s\n", security_line.c_str());
    const auto qos = ipc::qos::decision_monitor_reader();
    LivelinessEvents liveliness;
    ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get(), liveliness.listener());
    BeamPermit permit(PermitConfig{static_cast<std::int64_t>(deadline_ms * 1e6),
                                   static_cast<std::int64_t>(clock_tolerance_ms * 1e6)});
    LogInterlockOutput output;
    std::optional<DecisionLog> decision_log;
    if (!decision_log_path.empty()) decision_log.emplace(decision_log_path);
    report_clock_synchronisation(clock_tolerance_ms);
    std::printf("respgate-linac: room %s, deadline %.0f ms; permit OFF until a fresh enabling decision\n", room.c_str(),
                deadline_ms);
    std::fflush(stdout);
    sd_notify(0, "READY=1\nSTATUS=permit OFF");
    Watchdog watchdog;
    const std::int64_t start = monotonic_ns();
    output.set(false, start, "reason=\"start\"");
    bool last_permit = false;
    while (!g_stop && (duration_s <= 0 || static_cast<double>(monotonic_ns() - start) * 1e-9 < duration_s)) {
      decisions.take_each(
          std::chrono::milliseconds(5), [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t& info) {
            if (ipc::bounded_view(d.room_id) != room) return;  // another room's: neither trusted nor a conflict
            const std::uint64_t writer_before = permit.adopted_writer(), barrier_before = permit.barrier_seq();
            // The age of the picture of the patient it rests on: the wall-clock time since the
            // decision was made, plus how old its frame was then (both on the daemon's clock).
            const std::int64_t frame_age_at_decision_ns =
                d.capture_ns > 0 && d.decision_ns >= d.capture_ns ? d.decision_ns - d.capture_ns : 0;
            const std::int64_t age_at_receipt_ns = utc_ns() - d.decision_utc_ns + frame_age_at_decision_ns;
            const std::int64_t received_ns = monotonic_ns();
            const bool accepted = permit.on_decision({info.publication_handle, d.decision_seq, d.qualified_since_seq,
                                                      d.beam_enable, d.hold_reasons, received_ns, age_at_receipt_ns});
            if (decision_log)
              decision_log->record({received_ns, info.publication_handle, d.decision_seq, d.frame_seq, d.capture_ns,
                                    d.decision_ns, d.qualified_since_seq, d.hold_reasons, d.beam_enable,
                                    age_at_receipt_ns, accepted});
            say_why_waiting(permit, writer_before, barrier_before);
          });
      if (liveliness.drain([&](const LivelinessEvent& e) { permit.on_writer_alive(e.writer, e.alive); }))
        permit.on_liveliness_unknown();
      const std::int64_t now = monotonic_ns();
      const PermitOffReason why = permit.off_reason(now);
      char text[200];
      std::snprintf(text, sizeof text, "reason=\"%s\" decision_seq=%llu decision_age_ms=%.1f", describe(why),
                    static_cast<unsigned long long>(permit.newest_seq()),
                    permit.newest_age_ns(now) >= 0 ? static_cast<double>(permit.newest_age_ns(now)) * 1e-6 : -1.0);
      const bool on = why == PermitOffReason::kNone;
      output.set(on, now, text);
      if (on != last_permit) sd_notify(0, on ? "STATUS=permit ON" : "STATUS=permit OFF");
      last_permit = on;
      static_cast<void>(decisions.matched_publications());  // the reader answers (throws if not)
      watchdog.feed(now);
    }
    output.set(false, monotonic_ns(), "reason=\"stopping\"");
    sd_notify(0, "STOPPING=1");
    std::printf(
        "respgate-linac: %llu decisions accepted, %llu refused (duplicate, out of order, conflicting, or "
        "%llu of them delayed or from the future)\n",
        static_cast<unsigned long long>(permit.accepted()), static_cast<unsigned long long>(permit.rejected()),
        static_cast<unsigned long long>(permit.untimely()));
    if (decision_log && decision_log->dropped() > 0)
      std::printf("respgate-linac: %llu decision log entries dropped (the log's writer fell behind)\n",
                  static_cast<unsigned long long>(decision_log->dropped()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "respgate-linac: %s\n", e.what());
    return exit_code::kRefused;  // a failure at run time: DDS, the decision log's file
  }
  return exit_code::kSuccess;
}
