// respgated: the respiratory gating daemon. Wires the frame source, the real-time threads,
// DDS, logging, signals and systemd together; the computation itself lives in core/.
//
//   acquisition (RT) -> [frame pool rings] -> processing (RT) -> [result ring] -> publisher -> DDS
//   DDS Command -> command thread -> [command ring] -> processing (between frames) -> [outcome
//   ring] -> command thread -> DDS CommandAck                     [commands/issue 4]
//   publisher -> [record ring] -> recorder -> session file; processing -> [record frame pool]
//   -> recorder (frames, when recorded)                            [recording/issue 5]
//   main thread: signals, systemd notify/watchdog (fed only while every thread beats:
//   supervision.hpp), duration
#include <csignal>
#include <cstdio>
#include <future>
#include <iostream>
#include <memory>
#include <thread>

#include <CLI/CLI.hpp>
#include "daemon/common/cli_checks.hpp"
#include <spdlog/async.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include "daemon/respgated/acquisition_loop.hpp"
#include "daemon/respgated/command_loop.hpp"  // [commands/issue 4]
#include "daemon/respgated/clock.hpp"
#include "daemon/respgated/config.hpp"
#include "daemon/respgated/couch_check_loop.hpp"
#include "daemon/respgated/duplicate_daemon.hpp"
#include "daemon/respgated/processing_loop.hpp"
#include "daemon/respgated/recorded_commands.hpp"
#include "daemon/respgated/publisher_loop.hpp"
#include "daemon/respgated/realtime.hpp"
#include "daemon/respgated/recorder_loop.hpp"  // [recording/issue 5]
#include "daemon/respgated/supervision.hpp"
#include "drivers/replay/replay_source.hpp"     // [replay/issue 5]
#include "drivers/sim/sim_phantom.hpp"
#include "ipc/dds_error.hpp"
#include "ipc/participant.hpp"
#include "ipc/security.hpp"

#ifndef RESPGATE_VERSION
#define RESPGATE_VERSION "0.0.0"
#endif

namespace {

constexpr int kExitConfig = 78;  // EX_CONFIG: the unit's RestartPreventExitStatus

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

const char* quantity_name(respgate::GatingQuantity q) {
  return q == respgate::GatingQuantity::kVolume ? "volume_ml" : "displacement_mm";
}

// [replay/issue 5] The configured frame source: the phantom, or a recorded session.
std::unique_ptr<respgate::FrameSource> make_source(const respgate::DaemonConfig& cfg) {
  if (cfg.source_kind == "replay") {
    respgate::ReplayOptions replay;
    replay.path = cfg.replay_file;
    replay.realtime_pacing = cfg.replay_realtime_pacing;
    replay.loops = cfg.replay_loops;
    return std::make_unique<respgate::ReplaySource>(replay);
  }
  return std::make_unique<respgate::SimPhantom>(cfg.sim);
}

// [recording/issue 5] "2026-12-13T03:56:01Z" and "20261213T035601Z" (for file names).
std::string utc_text(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, format, &tm);
  return text;
}

std::string recording_directory(const respgate::DaemonConfig& cfg) {
  if (!cfg.recording.directory.empty()) return cfg.recording.directory;
  const char* state = std::getenv("STATE_DIRECTORY");  // systemd's StateDirectory= (may list several)
  if (state == nullptr || *state == '\0') return {};
  std::string dir = state;
  dir = dir.substr(0, dir.find(':'));
  return dir + "/sessions";
}

respgate::recording::SessionHeader session_header(const respgate::DaemonConfig& cfg, const respgate::FrameSource& source) {
  respgate::recording::SessionHeader h;
  h.created_utc = utc_text("%Y-%m-%dT%H:%M:%SZ");
  h.room_id = cfg.room_id;
  h.source.kind = cfg.source_kind;
  h.source.model = source.describe();
  h.source.notes = std::string("respgated ") + RESPGATE_VERSION;
  h.camera = source.intrinsics();
  h.depth_unit_mm = source.depth_unit_mm();
  h.frame_rate_hz = source.frame_rate_hz();
  h.truth_channels = source.truth_channels();
  if (cfg.source_kind == "sim" && cfg.sim.raw_phase) h.modulation_hz = cfg.sim.modulation_hz;
  return h;
}

// Every thread's heartbeat under supervision, from now on (before the threads start).
void watch_threads(respgate::ThreadSupervisor& supervisor, respgate::SharedState& state, std::int64_t period_ns, bool recorder,
                   bool couch_check) {
  using respgate::WatchedThread;
  const respgate::WatchTimeouts t = respgate::watch_timeouts(period_ns);
  const std::int64_t now = respgate::monotonic_ns();
  for (auto* beat : {&state.acquisition, &state.processing, &state.publisher, &state.commands, &state.recorder,
                     &state.couch_check})
    beat->beat(now);
  supervisor.watch(WatchedThread::kAcquisition, state.acquisition, t.acquisition_ns);
  supervisor.watch(WatchedThread::kProcessing, state.processing, t.processing_ns);
  supervisor.watch(WatchedThread::kPublisher, state.publisher, t.publisher_ns);
  supervisor.watch(WatchedThread::kCommands, state.commands, t.commands_ns);
  if (recorder) supervisor.watch(WatchedThread::kRecorder, state.recorder, t.recorder_ns);
  if (couch_check) supervisor.watch(WatchedThread::kCouchCheck, state.couch_check, t.couch_check_ns);
}

// The room is served already: by a process on this host holding the room's lock file, or by
// a daemon seen over DDS. The message says what to do.
int refuse_served_room(const std::string& room, const std::string& by) {
  spdlog::critical("room {} is served already by {}; not starting (exit code {}). Stop the other respgated first, or "
                   "give this one the room it is meant for (daemon.room_id).",
                   room, by, respgate::kExitRoomServed);
  spdlog::shutdown();
  return respgate::kExitRoomServed;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace respgate;
  CLI::App app{"respgated: markerless respiratory gating from a Time-of-Flight camera"};
  std::string config_path;
  double duration_s = 0.0;
  bool print_config = false, check_only = false, arm_at_start = false;
  bool require_security = false;
  app.add_option("-c,--config", config_path, "TOML configuration file (default: the built-in configuration)");
  app.add_option("--duration", duration_s, "Stop after this many seconds (0: run until SIGINT/SIGTERM)")
      ->check(respgate::cli::Finite)
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--print-config", print_config, "Print every configuration key with its default and exit");
  app.add_flag("--check-config", check_only, "Validate the configuration and exit");
  app.add_flag("--arm-at-start", arm_at_start, "Start armed (simulated or replayed source only: demos and tests)");
  app.add_flag("--require-security", require_security,
               "Refuse to start without DDS Security (exit 77) unless security.development_setup = true (the systemd unit)");
  // [replay/issue 5]
  std::string replay_file;
  bool replay_fast = false;
  int replay_loops = -1;
  app.add_option("--replay", replay_file, "Run a recorded session file instead of the configured source");
  app.add_flag("--replay-fast", replay_fast, "With --replay: as fast as processing goes, not at the recorded pace");
  bool replay_couch_check = false;
  app.add_flag("--replay-couch-check", replay_couch_check,
               "With --replay: run the live couch re-check too (QA; daemon.replay_couch_check)");
  app.add_option("--replay-loops", replay_loops, "With --replay: play the file this many times (0: for ever)")
      ->check(respgate::cli::Finite)
      ->check(CLI::NonNegativeNumber);
  std::string record_dir;
  app.add_option("--record-dir", record_dir, "Record the session into this directory (recording.directory)");
  bool skip_duplicate_check = false;
  app.add_flag("--skip-duplicate-check", skip_duplicate_check,
               "Tests only: start without looking for another respgated of the room, neither the lock file nor over "
               "DDS (simulated or replayed source only)");
  CLI11_PARSE(app, argc, argv);

  if (print_config) {
    std::cout << default_config_toml();
    return 0;
  }
  ConfigResult loaded = config_path.empty() ? parse_config("", "<built-in>") : load_config_file(config_path);
  if (loaded.ok() && !replay_file.empty()) {  // [replay/issue 5]
    loaded.config.source_kind = "replay";
    loaded.config.replay_file = replay_file;
    if (replay_fast) loaded.config.replay_realtime_pacing = false;
    if (replay_loops >= 0) loaded.config.replay_loops = replay_loops;
    if (replay_couch_check) loaded.config.replay_couch_check = true;
  } else if (loaded.ok() && (replay_fast || replay_loops >= 0 || replay_couch_check)) {
    loaded.errors.push_back(
        {"source.replay_file", "--replay-fast, --replay-loops and --replay-couch-check need --replay FILE"});
  }
  if (loaded.ok() && !record_dir.empty()) loaded.config.recording.directory = record_dir;
  // [recording/issue 5] Audit mode without anywhere to record would hold for ever: refuse it now.
  if (loaded.ok() && loaded.config.recording.audit_required && recording_directory(loaded.config).empty())
    loaded.errors.push_back({"recording.audit_required", "needs recording.directory (or systemd's StateDirectory=)"});
  if (loaded.ok() && arm_at_start) {
    if (loaded.config.source_kind != "sim" && loaded.config.source_kind != "replay") {
      loaded.errors.push_back({"gate.arm_at_start", "--arm-at-start is allowed only with the simulated or replayed source"});
    } else {
      loaded.config.arm_at_start = true;
    }
  }
  if (loaded.ok() && skip_duplicate_check && loaded.config.source_kind != "sim" && loaded.config.source_kind != "replay")
    loaded.errors.push_back({"--skip-duplicate-check", "allowed only with the simulated or replayed source"});
  if (!loaded.ok()) {
    std::cerr << loaded.describe_errors(config_path.empty() ? "<built-in>" : config_path);
    std::cerr << "respgated: configuration refused; nothing started\n";
    return kExitConfig;
  }
  if (check_only) {
    std::cout << "configuration OK\n";
    return 0;
  }
  // [replay/issue 5] A fast replay keeps a core busy by design: never under SCHED_FIFO, where it
  // would starve everything else on that core.
  const bool fast_replay_unscheduled = loaded.config.source_kind == "replay" && !loaded.config.replay_realtime_pacing &&
                                       loaded.config.realtime;
  if (fast_replay_unscheduled) loaded.config.realtime = false;
  const DaemonConfig cfg = loaded.config;
  setup_logging(cfg.log_level);
  if (fast_replay_unscheduled) spdlog::info("fast replay: real-time scheduling not requested");

  // Signals are taken synchronously by the main thread only: block them before any thread starts.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  // [recording/issue 5] A file-size limit must give the recorder EFBIG (a write error it
  // reports and survives), not kill the daemon beside the LINAC.
  std::signal(SIGXFSZ, SIG_IGN);

  if (cfg.realtime) {
    if (const std::string err = lock_memory(); !err.empty()) spdlog::warn("mlockall refused ({}); memory is not locked", err);
  }

  // One daemon per room on this host: the lock is held until the process ends.
  std::unique_ptr<RoomLock> room_lock;
  if (const std::string dir = room_lock_directory(); !dir.empty() && !skip_duplicate_check) {
    room_lock = std::make_unique<RoomLock>(dir, cfg.room_id);
    if (room_lock->busy())
      return refuse_served_room(cfg.room_id, "another process on this host (lock file " + room_lock->path() +
                                                 (room_lock->holder_pid() > 0 ? ", pid " + std::to_string(room_lock->holder_pid()) : "") + ")");
    if (!room_lock->held())
      spdlog::warn("room lock file {}: {}; only the DDS check guards against a second daemon", room_lock->path(), room_lock->error());
  }

  try {
    // The participant is created on the main (non-real-time) thread: Cyclone's own threads
    // inherit its scheduling. First of all, so that the search for another daemon of the room
    // (discovery takes a while) runs while the source and pipeline are built.
    ipc::Participant participant(ipc::Partition::room(cfg.room_id));
    const ipc::SecurityState security = ipc::security_state(participant);
    const ipc::SecurityVerdict verdict =
        ipc::judge_security(security, require_security, cfg.security_development_setup);
    const std::string security_line =
        ipc::security_message(verdict, security, participant.partition(), "security.development_setup = true");
    if (verdict == ipc::SecurityVerdict::kRefused) {
      spdlog::critical("{}", security_line);
      spdlog::shutdown();
      return ipc::kExitUnsecured;
    }
    if (verdict == ipc::SecurityVerdict::kSecured) spdlog::info("{}", security_line);
    else spdlog::warn("{}", security_line);
    std::future<ServingDaemon> serving;
    if (!skip_duplicate_check)
      serving = std::async(std::launch::async, [&] {
        return find_serving_daemon(participant, cfg.room_id, std::chrono::milliseconds(cfg.duplicate_check_ms));
      });
    auto source = make_source(cfg);
    const bool replay = cfg.source_kind == "replay";
    const double frame_rate_hz = source->frame_rate_hz();
    const auto period_ns = static_cast<std::int64_t>(1e9 / frame_rate_hz);
    auto pipeline = std::make_unique<Pipeline>(source->intrinsics(), cfg.pipeline);
    auto pool = std::make_unique<DaemonFramePool>(source->intrinsics().width, source->intrinsics().height);
    auto results = std::make_unique<ResultRing>();
    auto timings = std::make_unique<TimingRing>();
    auto snapshots = std::make_unique<SnapshotPool>(source->intrinsics().width, source->intrinsics().height);
    CouchCheckParams couch_check_params;
    couch_check_params.min_amplitude = cfg.pipeline.min_amplitude;  // the pipeline's points
    auto couch_monitor = std::make_unique<CouchMonitor>(source->intrinsics(), cfg.pipeline.couch, couch_check_params);
    auto command_channel = std::make_unique<CommandChannel>();  // [commands/issue 4]
    auto processing_command_records = std::make_unique<CommandRecordRing>();
    auto refused_command_records = std::make_unique<CommandRecordRing>();
    SharedState state;
    state.armed = cfg.arm_at_start;
    // A recorded session's commands are re-applied before the frames they preceded, and its
    // arming at the start is the recorded one (a file without them: as configured).
    RecordedCommands recorded;
    if (replay) {
      recorded = read_recorded_commands(cfg.replay_file, layout_region_names(cfg.pipeline.segmentation.layout));
      for (const auto& problem : recorded.problems) spdlog::warn("replay: {}", problem);
      if (recorded.armed_at_start) state.armed = *recorded.armed_at_start;
      if (recorded.armed_at_start || !recorded.commands.empty())
        spdlog::info("replay: the session started {}; {} recorded commands are re-applied at their frames",
                     state.armed.load() ? "armed" : "disarmed", recorded.commands.size());
    }
    PublisherHealth health;

    // [recording/issue 5] The session file, opened before the threads start.
    auto record_ring = std::make_unique<RecordDecisionRing>();
    std::unique_ptr<RecordFramePool> record_frames;
    if (cfg.recording.frames)
      record_frames = std::make_unique<RecordFramePool>(source->intrinsics().width, source->intrinsics().height);
    const std::string record_dir_path = recording_directory(cfg);
    std::string recording_path, recording_error;
    std::unique_ptr<RecordSink> record_sink;
    if (!record_dir_path.empty()) {
      record_sink = open_session_file(record_dir_path, cfg.room_id + "_" + utc_text("%Y%m%dT%H%M%SZ"), recording_path,
                                      recording_error);
      if (record_sink) {
        spdlog::info("recording the session to {} ({})", recording_path,
                     cfg.recording.frames ? "frames, signals and decisions" : "signals and decisions");
      } else {
        spdlog::error("recording: {}{}", recording_error,
                      cfg.recording.audit_required ? "; audit required: the beam is held (recording_failed)" : "");
      }
    } else {
      spdlog::warn("recording off: no recording.directory, and not started by systemd (StateDirectory=)");
    }
    RecorderOptions rec_options;
    rec_options.header = session_header(cfg, *source);
    rec_options.region_names = layout_region_names(cfg.pipeline.segmentation.layout);
    rec_options.frames = cfg.recording.frames;
    rec_options.audit_max_lag_ns = static_cast<std::int64_t>(cfg.recording.audit_max_lag_ms) * 1'000'000;
    rec_options.processing_commands = processing_command_records.get();
    rec_options.refused_commands = refused_command_records.get();
    rec_options.limits = cfg.limits;
    rec_options.armed_at_start = state.armed.load();
    const bool recording_on = !record_dir_path.empty();
    std::atomic<bool> recorder_stop{false};

    if (serving.valid()) {
      const ServingDaemon other = serving.get();
      if (other.found)
        return refuse_served_room(cfg.room_id, "another respgated seen over DDS (participant " + other.participant +
                                                   ", version " + other.version + ", " + other.state + ", source: " +
                                                   other.source + ")");
    } else {
      spdlog::warn("--skip-duplicate-check: not looking for another respgated of room {} at start (tests only)", cfg.room_id);
    }

    PublisherOptions pub_options;
    pub_options.room_id = cfg.room_id;
    pub_options.source_description = source->describe();
    pub_options.gating_region = cfg.gate_region;
    pub_options.gating_quantity = quantity_name(cfg.pipeline.gate.quantity);
    pub_options.region_names = layout_region_names(cfg.pipeline.segmentation.layout);  // [regions/issue 3]
    pub_options.version = RESPGATE_VERSION;
    pub_options.secured = security.secured;
    pub_options.frame_period_ns = period_ns;
    // Twice the frame timeout: on a live source a decision normally reaches the publisher within
    // milliseconds of its frame; later than this, the daemon was suspended with decisions queued.
    if (!replay)
      pub_options.stale_after_ns =
          2 * static_cast<std::int64_t>(cfg.frame_timeout_periods * static_cast<double>(period_ns));
    pub_options.status_period_ns = static_cast<std::int64_t>(cfg.status_period_ms) * 1'000'000;
    pub_options.record = recording_on ? record_ring.get() : nullptr;  // [recording/issue 5]
    pub_options.recording_file = recording_path;

    ProcessingOptions proc_options;
    proc_options.realtime = cfg.realtime;
    proc_options.rt_priority = cfg.rt_priority;
    proc_options.frame_period_ns = period_ns;
    proc_options.frame_timeout_periods = cfg.frame_timeout_periods;
    proc_options.snapshot_every_frames = static_cast<std::uint64_t>(std::max(1.0, cfg.couch_check_period_s * frame_rate_hz));
    proc_options.replay = replay;  // [replay/issue 5]
    proc_options.record_frames = recording_on ? record_frames.get() : nullptr;  // [recording/issue 5]
    proc_options.audit_required = cfg.recording.audit_required;
    proc_options.limits = cfg.limits;
    proc_options.command_records = recording_on ? processing_command_records.get() : nullptr;
    proc_options.recorded_commands = recorded.commands.empty() ? nullptr : &recorded.commands;
    if (!recording_on) state.recording = static_cast<int>(SharedState::Recording::kOff);

    // [commands/issue 4]
    CommandLoopOptions cmd_options;
    cmd_options.context.room_id = cfg.room_id;
    cmd_options.context.region_names = pub_options.region_names;
    cmd_options.context.window_unit = cfg.pipeline.gate.window_unit;
    cmd_options.context.hysteresis = cfg.pipeline.gate.hysteresis;
    cmd_options.context.limits = cfg.limits;
    cmd_options.context.rate_per_s = cfg.command_rate_per_s;
    cmd_options.context.burst = cfg.command_burst;
    cmd_options.initial_state = snapshot_gate_state(*pipeline, state.armed.load());
    cmd_options.records = recording_on ? refused_command_records.get() : nullptr;

    AcquisitionOptions acq_options;
    acq_options.realtime = cfg.realtime;
    acq_options.rt_priority = cfg.rt_priority;
    acq_options.read_timeout_ns = 2 * period_ns;
    acq_options.wait_for_free_slot = replay;  // [replay/issue 5]
    acq_options.reopen = !replay;
    acq_options.lost_after_ns = std::max<std::int64_t>(static_cast<std::int64_t>(cfg.source_lost_after_ms) * 1'000'000, 3 * period_ns);
    const auto lost_restart_ns = static_cast<std::int64_t>(cfg.source_lost_restart_s * 1e9);  // 0: never

    spdlog::info("respgated {} room {}: {}; gate on {}.{} window [{}, {}], {}", RESPGATE_VERSION, cfg.room_id,
                 source->describe(), cfg.gate_region, pub_options.gating_quantity, cfg.pipeline.gate.window_lower,
                 cfg.pipeline.gate.window_upper, cfg.arm_at_start ? "ARMED at start (simulation)" : "not armed");

    ThreadSupervisor supervisor;
    watch_threads(supervisor, state, period_ns, recording_on, !replay);
    pub_options.supervisor = &supervisor;
    std::thread publisher([&] { run_publisher(participant, *results, *timings, state, health, pub_options); });
    std::thread processing(
        [&] { run_processing(*pipeline, *pool, *results, *timings, *snapshots, *command_channel, state, proc_options); });
    std::thread commands([&] { run_commands(participant, *command_channel, state, cmd_options); });  // [commands/issue 4]
    // [replay/issue 5] Not on a replay: its verdicts arrive at moments that depend on thread
    // timing, and a replay must decide exactly as the offline one (the pipeline's own per-frame
    // couch check still runs).
    // daemon.replay_couch_check / --replay-couch-check: on anyway, for QA of the re-check.
    std::thread couch_check;
    if (!replay || cfg.replay_couch_check) {
      if (replay) spdlog::info("replay with the live couch re-check (decisions depend on its timing)");
      couch_check = std::thread([&] { run_couch_check(*couch_monitor, *snapshots, state, cfg.couch_check_misses); });
    }
    std::thread recorder;  // [recording/issue 5]
    if (recording_on)
      recorder = std::thread(
          [&] { run_recorder(record_sink.get(), *record_ring, record_frames.get(), state, rec_options, recorder_stop); });
    std::thread acquisition([&] { run_acquisition(*source, *pool, state, acq_options); });

    const std::int64_t start_ns = monotonic_ns();
    std::uint64_t watchdog_usec = 0;
    const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0;
    std::int64_t last_ping_ns = 0;
    bool ready = false, rt_reported = false;
    bool geometry_reported = false;
    bool lost_restart_reported = false;
    bool publisher_late = false;  // the publisher reports the other threads; main reports it
    while (true) {
      timespec wait{0, 50'000'000};
      const int sig = sigtimedwait(&signals, nullptr, &wait);
      if (sig == SIGINT || sig == SIGTERM) {
        spdlog::info("signal {}: stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");
        break;
      }
      const std::int64_t now = monotonic_ns();
      if (duration_s > 0 && static_cast<double>(now - start_ns) * 1e-9 >= duration_s) {
        spdlog::info("duration of {} s reached: stopping", duration_s);
        break;
      }
      if (state.source_ended.load()) {
        spdlog::info("frame source ended: stopping");
        break;
      }
      if (!ready && health.first_decision.load()) {
        ready = true;
        sd_notify(0, "READY=1\nSTATUS=gating");
        spdlog::info("ready: decisions published");
      }
      if (!rt_reported && now - start_ns > 500'000'000) {
        rt_reported = true;
        if (cfg.realtime && !(state.realtime_acquisition.load() && state.realtime_processing.load()))
          spdlog::warn("SCHED_FIFO refused (no privilege or RT group scheduling); running with normal scheduling");
      }
      if (!geometry_reported && state.frames_processed.load() > 0 && (state.last_hold_reasons.load() & (kHoldNoCouch | kHoldNoPatient)) == 0 &&
          state.decisions_published.load() > 0) {
        geometry_reported = true;
        spdlog::info("couch and patient found; regions frozen");
      }
      // The systemd watchdog is fed only while every thread beats and decisions flow, and not
      // once the camera has been lost for source_lost_restart_s: then systemd restarts the
      // daemon, the last resort (the unit's comments).
      const LateMask late = supervisor.late(now);
      const bool threads_beat = late == 0;
      if (const bool p = (late & late_bit(WatchedThread::kPublisher)) != 0; p != publisher_late) {
        if (p)
          spdlog::error("watchdog: the publisher thread missed its heartbeat ({} ms); the systemd watchdog is not fed",
                        supervisor.timeout_ns(WatchedThread::kPublisher) / 1'000'000);
        else
          spdlog::warn("watchdog: the publisher thread beats again");
        publisher_late = p;
      }
      const bool decisions_fresh = now - state.last_decision_published_ns.load() < 3 * period_ns;
      const bool camera_given_up = lost_restart_ns > 0 && state.source_lost.load() &&
                                   now - state.last_frame_ns.load() > lost_restart_ns;
      if (camera_given_up && !lost_restart_reported) {
        spdlog::critical("camera: no frame for {} s (daemon.source_lost_restart_s){}", lost_restart_ns / 1'000'000'000,
                         watchdog ? "; the systemd watchdog is no longer fed: systemd restarts respgated (last resort)"
                                  : "; not under a systemd watchdog: reopening goes on");
      }
      lost_restart_reported = camera_given_up;
      if (watchdog && threads_beat && decisions_fresh && !camera_given_up &&
          now - last_ping_ns >= static_cast<std::int64_t>(watchdog_usec) * 500) {
        sd_notify(0, "WATCHDOG=1");
        last_ping_ns = now;
      }
    }
    sd_notify(0, "STOPPING=1");
    state.running = false;
    acquisition.join();
    processing.join();
    if (couch_check.joinable()) couch_check.join();
    commands.join();  // [commands/issue 4]
    publisher.join();
    recorder_stop.store(true, std::memory_order_release);  // [recording/issue 5] after the last decision
    if (recorder.joinable()) recorder.join();
    spdlog::info("stopped: {} frames received, {} dropped, {} processed, {} decisions published ({} without a frame), "
                 "{} results dropped, {} frames decided late (processing_overrun)",
                 state.frames_received.load(), state.frames_dropped.load(), state.frames_processed.load(),
                 state.decisions_published.load(), state.missing_frame_decisions.load(), state.results_dropped.load(),
                 state.overruns.load());
    spdlog::info("commands: {} received, {} accepted, {} refused, {} dropped by the rate limit; {} for other rooms ignored",
                 state.commands_received.load(), state.commands_accepted.load(), state.commands_refused.load(),
                 state.commands_rate_limited.load(), state.commands_other_room.load());
    if (recording_on)  // [recording/issue 5]
      spdlog::info("recording: {} decisions and {} frames recorded to {}; {} decisions and {} frames not recorded, "
                   "{} bytes",
                   state.decisions_recorded.load(), state.frames_recorded.load(),
                   recording_path.empty() ? "(no file)" : recording_path, state.decisions_not_recorded.load(),
                   state.frames_not_recorded.load(), state.recording_bytes.load());
    if (auto* replay_source = dynamic_cast<ReplaySource*>(source.get())) {  // [replay/issue 5]
      for (const auto& issue : replay_source->issues())
        spdlog::warn("replay: {} at byte {}: {}", replay_file.empty() ? cfg.replay_file : replay_file, issue.offset, issue.message);
      spdlog::info("replay: {} frames in {} passes", replay_source->frames_delivered(), replay_source->loops_completed());
    }
  } catch (const std::exception& e) {
    spdlog::critical("fatal: {}", e.what());
    spdlog::shutdown();
    return 1;
  }
  spdlog::shutdown();
  return 0;
}
