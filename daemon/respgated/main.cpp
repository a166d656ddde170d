// respgated: the respiratory gating daemon. main() reads the configuration, makes sure this
// daemon is the room's only one and its DDS participant is as secure as required, opens the
// frame source and checks the configuration against its camera, builds the gating daemon
// (daemon.hpp: the loops and what they hand each other), starts it, serves
// systemd until it is told to stop (service.hpp), and stops it. The computation itself lives
// in core/. Exit status: daemon/common/exit_codes.hpp (docs/tools.md).
#include <csignal>
#include <future>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>

#include <spdlog/async.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include "daemon/common/dds_domain.hpp"
#include "daemon/common/exit_codes.hpp"
#include "daemon/common/version.hpp"
#include "daemon/respgated/command_line.hpp"
#include "daemon/respgated/config.hpp"
#include "daemon/respgated/daemon.hpp"
#include "daemon/respgated/duplicate_daemon.hpp"
#include "daemon/respgated/effective_config.hpp"
#include "daemon/respgated/realtime.hpp"
#include "daemon/respgated/service.hpp"
#include "ipc/participant.hpp"
#include "ipc/security.hpp"

namespace {

using namespace respgate;

using exit_code::kConfig;
static_assert(exit_code::kRoomServed == kExitRoomServed);
static_assert(exit_code::kUnsecured == ipc::kExitUnsecured);

void setup_logging(const std::string& level) {
  // Asynchronous: only non-real-time threads log, and even they never wait on the sink.
  spdlog::init_thread_pool(8192, 1);
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto logger = std::make_shared<spdlog::async_logger>("respgated", sink, spdlog::thread_pool(),
                                                       spdlog::async_overflow_policy::overrun_oldest);
  logger->set_level(spdlog::level::from_str(level));
  // systemd's journal adds its own timestamps; under a terminal ours help.
  logger->set_pattern(std::getenv("INVOCATION_ID") ? "%l: %v" : "%H:%M:%S.%e %l: %v");
  spdlog::set_default_logger(logger);
}

// Signals are taken synchronously by the main thread only: blocked before any thread starts.
sigset_t block_stop_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  // A file-size limit must give the recorder EFBIG (a write error it reports and survives),
  // not kill the daemon beside the LINAC.
  std::signal(SIGXFSZ, SIG_IGN);
  return signals;
}

// A configuration that does not fit the opened source (its camera is known only now): refused
// as any configuration error, every one named, before the daemon is built.
int refuse_configuration(const std::vector<ConfigError>& errors, const std::string& source) {
  for (const ConfigError& error : errors)
    spdlog::critical("{}: {} (source: {}); configuration refused, nothing started (exit code {})", error.key,
                     error.message, source, kConfig);
  spdlog::shutdown();
  return kConfig;
}

// The room is served already: by a process on this host holding the room's lock file, or by
// a daemon seen over DDS. The message says what to do.
int refuse_served_room(const std::string& room, const std::string& by) {
  spdlog::critical(
      "room {} is served already by {}; not starting (exit code {}). Stop the other respgated first, or "
      "give this one the room it is meant for (daemon.room_id).",
      room, by, kExitRoomServed);
  spdlog::shutdown();
  return kExitRoomServed;
}

// One daemon per room on this host: the lock is held until the process ends. Null when the
// room is served already (the caller refuses to start) or when the check is skipped.
std::unique_ptr<RoomLock> lock_room(const std::string& room_id, bool skip, std::string& served_by) {
  const std::string dir = room_lock_directory();
  if (dir.empty() || skip) return nullptr;
  auto lock = std::make_unique<RoomLock>(dir, room_id);
  if (lock->busy()) {
    served_by = "another process on this host (lock file " + lock->path() +
                (lock->holder_pid() > 0 ? ", pid " + std::to_string(lock->holder_pid()) : "") + ")";
    return nullptr;
  }
  if (!lock->held())
    spdlog::warn("room lock file {}: {}; only the DDS check guards against a second daemon", lock->path(),
                 lock->error());
  return lock;
}

// Logs the participant's security; false: refused (--require-security without it).
bool judge_participant(const ipc::Participant& participant, const ipc::SecurityState& security, bool require,
                       const DaemonConfig& cfg) {
  const ipc::SecurityVerdict verdict = ipc::judge_security(security, require, cfg.security_development_setup);
  const std::string line =
      ipc::security_message(verdict, security, participant.partition(), "security.development_setup = true");
  if (verdict == ipc::SecurityVerdict::kRefused) {
    spdlog::critical("{}", line);
    return false;
  }
  if (verdict == ipc::SecurityVerdict::kSecured)
    spdlog::info("{}", line);
  else
    spdlog::warn("{}", line);
  return true;
}

// The configured source, or nothing when it is a camera that cannot be reached (absent,
// unplugged, busy, not streaming what is asked): exit 2, which systemd restarts, so that a
// camera plugged in later is found. Every other failure propagates (exit 1).
std::optional<ConfiguredSource> open_source(const DaemonConfig& cfg) {
  try {
    return make_source(cfg);
  } catch (const std::runtime_error& e) {
    if (cfg.source_kind != SourceKind::kUvc) throw;
    spdlog::critical("camera not reachable: {}; nothing started (exit code {})", e.what(), exit_code::kNoAnswer);
    return std::nullopt;
  }
}

std::string describe(const ServingDaemon& other) {
  return "another respgated seen over DDS (participant " + other.participant + ", version " + other.version + ", " +
         other.state + ", source: " + other.source + ")";
}

int run(const CommandLine& cl, DaemonConfig cfg, const cli::DomainChoice& domain, const EffectiveConfig& effective) {
  // A fast replay keeps a core busy by design: never under SCHED_FIFO, where it would starve
  // everything else on that core.
  const bool fast_replay_unscheduled =
      cfg.source_kind == SourceKind::kReplay && !cfg.replay_realtime_pacing && cfg.realtime;
  if (fast_replay_unscheduled) cfg.realtime = false;
  setup_logging(cfg.log_level);
  if (fast_replay_unscheduled) spdlog::info("fast replay: real-time scheduling not requested");
  spdlog::info("configuration {}: sha256 {} (respgated {}; respgated --print-config -c FILE prints it)",
               cl.config_path.empty() ? "<built-in>" : cl.config_path, effective.sha256, kVersion);
  const sigset_t signals = block_stop_signals();
  if (cfg.realtime) {
    if (std::string error; !lock_memory(error)) spdlog::warn("mlockall refused ({}); memory is not locked", error);
  }
  std::string served_by;
  const std::unique_ptr<RoomLock> room_lock = lock_room(cfg.room_id, cl.skip_duplicate_check, served_by);
  if (!served_by.empty()) return refuse_served_room(cfg.room_id, served_by);

  // The participant is created on the main (non-real-time) thread: Cyclone's own threads
  // inherit its scheduling. First of all, so that the search for another daemon of the room
  // (discovery takes a while) runs while the daemon is built.
  ipc::Participant participant(ipc::Partition::room(cfg.room_id), domain.domain);
  spdlog::info("room {}: joined {}", cfg.room_id, cli::describe_domain(participant, domain));
  const ipc::SecurityState security = ipc::security_state(participant);
  if (!judge_participant(participant, security, cl.require_security, cfg)) {
    spdlog::shutdown();
    return exit_code::kUnsecured;
  }
  std::future<ServingDaemon> serving;
  if (!cl.skip_duplicate_check)
    serving = std::async(std::launch::async, [&] {
      return find_serving_daemon(participant, cfg.room_id, std::chrono::milliseconds(cfg.duplicate_check_ms));
    });

  std::optional<ConfiguredSource> opened = open_source(cfg);
  if (!opened) return exit_code::kNoAnswer;
  ConfiguredSource source = std::move(*opened);
  if (const std::vector<ConfigError> refused = check_config_for_camera(cfg, source.source->intrinsics());
      !refused.empty())
    return refuse_configuration(refused, source.source->describe());
  GatingDaemon daemon(cfg, std::move(source), participant,
                      {kVersion, security.secured, effective.toml, effective.sha256});

  if (!serving.valid())
    spdlog::warn("--skip-duplicate-check: not looking for another respgated of room {} at start (tests only)",
                 cfg.room_id);
  else if (const ServingDaemon other = serving.get(); other.found)
    return refuse_served_room(cfg.room_id, describe(other));

  daemon.start();
  const StopCause cause =
      serve(daemon, signals, {cl.duration_s, cfg.realtime, static_cast<std::int64_t>(cfg.source_lost_restart_s * 1e9)});
  sd_notify(0, "STOPPING=1");
  daemon.stop();
  daemon.log_totals();
  return cause == StopCause::kLoopFailed ? exit_code::kRefused : exit_code::kSuccess;
}

}  // namespace

int main(int argc, char** argv) {
  CommandLine cl;
  if (const int exit_status = parse_command_line(argc, argv, cl); exit_status >= 0) return exit_status;
  if (cl.print_config && cl.config_path.empty()) {
    std::cout << default_config_toml();
    return exit_code::kSuccess;
  }
  const ConfigResult loaded = load_daemon_config(cl);
  if (!loaded.ok()) {
    std::cerr << loaded.describe_errors(cl.config_path.empty() ? "<built-in>" : cl.config_path);
    if (only_command_line_errors(loaded)) {
      std::cerr << "respgated: command line refused; nothing started\n";
      return exit_code::kUsage;
    }
    std::cerr << "respgated: configuration refused; nothing started\n";
    return kConfig;
  }
  cli::DomainChoice domain;
  try {
    domain = cli::choose_domain(cl.domain, loaded.config.dds_domain_id);
  } catch (const std::invalid_argument& e) {
    std::cerr << "respgated: " << e.what() << "; nothing started\n";
    return kConfig;
  }
  std::string why;
  const std::optional<EffectiveConfig> effective = effective_config_of_file(cl.config_path, loaded.config, why);
  if (!effective) {
    std::cerr << "respgated: " << why << "\nrespgated: configuration refused; nothing started\n";
    return kConfig;
  }
  if (cl.print_config) {
    std::cout << effective->toml;
    return exit_code::kSuccess;
  }
  if (cl.check_only) {
    std::cout << "configuration OK\n";
    return exit_code::kSuccess;
  }
  int status = exit_code::kRefused;  // a failure at run time
  try {
    status = run(cl, loaded.config, domain, *effective);
  } catch (const std::exception& e) {
    spdlog::critical("fatal: {}", e.what());
  }
  spdlog::shutdown();
  return status;
}
