#include "daemon/respgated/daemon.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "core/recording/recording_writer.hpp"
#include "daemon/respgated/couch_check_loop.hpp"
#include "drivers/clock.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "drivers/usb/libusb_uvc_transport.hpp"
#include "drivers/usb/uvc_frame_source.hpp"

namespace respgate {

namespace {

const char* quantity_name(GatingQuantity q) { return q == GatingQuantity::kVolume ? "volume_ml" : "displacement_mm"; }

// "2026-12-13T03:56:01Z" and "20261213T035601Z" (for file names).
std::string utc_text(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, format, &tm);
  return text;
}

uvc::UvcPixelLayout usb_layout(const std::string& name) {
  if (name == "z16_y16_planes") return uvc::UvcPixelLayout::kDepthThenAmplitudeY16;
  if (name == "z16_y16_interleaved") return uvc::UvcPixelLayout::kDepthAmplitudeInterleavedY16;
  if (name == "raw_planes") return uvc::UvcPixelLayout::kRawCorrelationPlanes16;
  return uvc::UvcPixelLayout::kDepthZ16;
}

// The camera over libusb; throws (naming the camera) when it cannot be opened: the service
// then exits and systemd restarts it, so a camera plugged in later is found.
std::unique_ptr<FrameSource> open_usb_camera(const UsbCameraConfig& usb) {
  uvc::UvcFrameSourceConfig c;
  c.request.vendor_id = usb.vendor_id;
  c.request.product_id = usb.product_id;
  c.request.serial = usb.serial;
  c.request.format = {static_cast<std::uint32_t>(usb.width), static_cast<std::uint32_t>(usb.height),
                      usb_layout(usb.layout)};
  if (!usb.format_guid.empty()) c.request.format_guid = uvc::parse_uvc_guid(usb.format_guid);
  c.request.frame_interval_100ns = static_cast<std::uint32_t>(std::lround(1e7 / usb.frame_rate_hz));
  c.intrinsics = CameraIntrinsics::with_fov(usb.width, usb.height, usb.hfov_deg);
  c.depth_unit_mm = static_cast<float>(usb.depth_unit_mm);
  c.amplitude_without_y16 = static_cast<std::uint16_t>(usb.amplitude_without_y16);
  c.raw.modulation_hz = usb.modulation_hz;
  return std::make_unique<uvc::UvcFrameSource>(std::make_unique<usb::LibusbUvcTransport>(), c);
}

}  // namespace

recording::SessionHeader session_header(const DaemonConfig& cfg, const FrameSource& source,
                                        const std::string& version) {
  recording::SessionHeader h;
  h.created_utc = utc_text("%Y-%m-%dT%H:%M:%SZ");
  h.room_id = cfg.room_id;
  h.source.kind = source_kind_name(cfg.source_kind);
  h.source.model = source.describe();
  h.source.notes = "respgated " + version;
  h.software_version = "respgated " + version;
  // What the pipeline works with, so that a replay of the file decides as this session did.
  h.camera = camera_model(cfg, source.intrinsics());
  if (cfg.camera_intrinsics) h.source.notes += ", camera intrinsics from " + cfg.intrinsics_file;
  h.depth_unit_mm = source.depth_unit_mm();
  h.frame_rate_hz = source.frame_rate_hz();
  h.truth_channels = source.truth_channels();
  if (cfg.source_kind == SourceKind::kSim && cfg.sim.raw_phase) h.modulation_hz = cfg.sim.modulation_hz;
  if (cfg.source_kind == SourceKind::kUvc && cfg.usb.layout == "raw_planes") h.modulation_hz = cfg.usb.modulation_hz;
  recording::Bytes encoded;
  if (std::string error; !recording::append_file_header(encoded, h, error))
    throw std::runtime_error("source " + source.describe() + " refused: " + error);
  return h;
}

ConfiguredSource make_source(const DaemonConfig& cfg) {
  switch (cfg.source_kind) {
    case SourceKind::kReplay: {
      ReplayOptions replay;
      replay.path = cfg.replay_file;
      replay.realtime_pacing = cfg.replay_realtime_pacing;
      replay.loops = cfg.replay_loops;
      auto source = std::make_unique<ReplaySource>(replay);
      ReplaySource* typed = source.get();
      return {std::move(source), typed};
    }
    case SourceKind::kUvc: return {open_usb_camera(cfg.usb), nullptr};
    case SourceKind::kSim: break;
  }
  return {std::make_unique<SimPhantom>(cfg.sim), nullptr};
}

std::string recording_directory(const DaemonConfig& cfg) {
  if (!cfg.recording.directory.empty()) return cfg.recording.directory;
  const char* state = std::getenv("STATE_DIRECTORY");  // systemd's StateDirectory= (may list several)
  if (state == nullptr || *state == '\0') return {};
  std::string dir = state;
  dir = dir.substr(0, dir.find(':'));
  return dir + "/sessions";
}

GatingDaemon::GatingDaemon(const DaemonConfig& cfg, ConfiguredSource source, ipc::Participant& participant,
                           const DaemonIdentity& identity)
    : cfg_(cfg),
      participant_(participant),
      identity_(identity),
      source_(std::move(source)),
      replay_(cfg.source_kind == SourceKind::kReplay),
      frame_period_ns_(static_cast<std::int64_t>(1e9 / source_.source->frame_rate_hz())) {
  recorder_options_.header = session_header(cfg_, *source_.source, identity_.version);  // first: it may refuse
  recorder_options_.header.config_toml = identity_.config_toml;
  recorder_options_.header.config_sha256 = identity_.config_sha256;
  // The header's camera model: camera.intrinsics_file's or the source's (the size is the
  // source's either way, checked in main()).
  const CameraIntrinsics camera = recorder_options_.header.camera;
  if (cfg_.camera_intrinsics)
    spdlog::info(
        "camera intrinsics from {} instead of the source's: fx {} fy {} cx {} cy {} k1 {} k2 {} k3 {} p1 {} p2 {}",
        cfg_.intrinsics_file, camera.fx, camera.fy, camera.cx, camera.cy, camera.k1, camera.k2, camera.k3, camera.p1,
        camera.p2);
  pipeline_ = std::make_unique<Pipeline>(camera, cfg_.pipeline);
  frames_ = std::make_unique<DaemonFramePool>(camera.width, camera.height);
  results_ = std::make_unique<ResultRing>();
  timings_ = std::make_unique<TimingRing>();
  // The couch re-check looks at the pipeline's filtered frames: binned when the filters bin.
  const CameraIntrinsics& processing = pipeline_->processing_intrinsics();
  snapshots_ = std::make_unique<SnapshotPool>(processing.width, processing.height);
  CouchCheckParams couch_check_params;
  couch_check_params.min_amplitude = cfg_.pipeline.min_amplitude;  // the pipeline's points
  couch_monitor_ = std::make_unique<CouchMonitor>(processing, cfg_.pipeline.couch, couch_check_params);
  command_channel_ = std::make_unique<CommandChannel>();
  processing_command_records_ = std::make_unique<CommandRecordRing>();
  refused_command_records_ = std::make_unique<CommandRecordRing>();
  state_.armed = cfg_.arm_at_start;
  // A recorded session's commands are re-applied before the frames they preceded, and its
  // arming at the start is the recorded one (a file without them: as configured).
  if (replay_) {
    recorded_ = read_recorded_commands(cfg_.replay_file, layout_region_names(cfg_.pipeline.segmentation.layout));
    for (const auto& problem : recorded_.problems) spdlog::warn("replay: {}", problem);
    if (recorded_.armed_at_start) state_.armed = *recorded_.armed_at_start;
    if (recorded_.armed_at_start || !recorded_.commands.empty())
      spdlog::info("replay: the session started {}; {} recorded commands are re-applied at their frames",
                   state_.armed.load() ? "armed" : "disarmed", recorded_.commands.size());
  }
  build_recording();
  build_options();
  // Not on a replay: the live re-check's verdicts arrive at moments that depend on thread
  // timing, and a replay must decide exactly as the offline one (the pipeline's own per-frame
  // couch check still runs). daemon.replay_couch_check / --replay-couch-check: on anyway, for
  // QA of the re-check.
  couch_check_on_ = !replay_ || cfg_.replay_couch_check;
  spdlog::info("respgated {} room {}: {}; gate on {}.{} window [{}, {}], {}", identity_.version, cfg_.room_id,
               source_.source->describe(), cfg_.gate_region, publisher_options_.gating_quantity,
               cfg_.pipeline.gate.window_lower, cfg_.pipeline.gate.window_upper,
               cfg_.arm_at_start ? "ARMED at start (simulation)" : "not armed");
}

GatingDaemon::~GatingDaemon() { stop(); }

// The session file, opened before the loops start.
void GatingDaemon::build_recording() {
  const CameraIntrinsics& camera = source_.source->intrinsics();
  record_ring_ = std::make_unique<RecordDecisionRing>();
  if (cfg_.recording.frames) record_frames_ = std::make_unique<RecordFramePool>(camera.width, camera.height);
  const std::string dir = recording_directory(cfg_);
  recording_on_ = !dir.empty();
  if (!recording_on_) {
    spdlog::warn("recording off: no recording.directory, and not started by systemd (StateDirectory=)");
    state_.recording = static_cast<int>(SharedState::Recording::kOff);
    return;
  }
  std::string error;
  record_sink_ = open_session_file(dir, cfg_.room_id + "_" + utc_text("%Y%m%dT%H%M%SZ"), recording_path_, error);
  if (record_sink_) {
    spdlog::info("recording the session to {} ({})", recording_path_,
                 cfg_.recording.frames ? "frames, signals and decisions" : "signals and decisions");
    build_rotation(dir);
  } else
    spdlog::error("recording: {}{}", error,
                  cfg_.recording.audit_required ? "; audit required: the beam is held (recording_failed)" : "");
}

// The session's later files are named after its first, with the file's index: in time order
// when sorted by name ('_' sorts after '.').
void GatingDaemon::build_rotation(const std::string& dir) {
  RecorderOptions& rec = recorder_options_;
  const std::string stem = std::filesystem::path(recording_path_).stem().string();
  rec.header.session_id = stem;
  rec.header.file_index = 0;
  rec.directory = dir;
  rec.current_path = recording_path_;
  rec.max_file_ns = static_cast<std::int64_t>(cfg_.recording.max_file_minutes * 60e9);
  rec.max_total_bytes = static_cast<std::uint64_t>(cfg_.recording.max_total_gb * 1e9);
  rec.open_next = [dir, stem](int index, recording::SessionHeader& header, std::string& path, std::string& error) {
    header.created_utc = utc_text("%Y-%m-%dT%H:%M:%SZ");
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "_%06d", index);
    return open_session_file(dir, stem + suffix, path, error);
  };
}

void GatingDaemon::build_options() {
  const std::vector<std::string> region_names = layout_region_names(cfg_.pipeline.segmentation.layout);

  RecorderOptions& rec = recorder_options_;
  rec.region_names = region_names;
  rec.frames = cfg_.recording.frames;
  rec.audit_max_lag_ns = static_cast<std::int64_t>(cfg_.recording.audit_max_lag_ms) * 1'000'000;
  rec.processing_commands = processing_command_records_.get();
  rec.refused_commands = refused_command_records_.get();
  rec.limits = cfg_.limits;
  rec.armed_at_start = state_.armed.load();

  PublisherOptions& pub = publisher_options_;
  pub.room_id = cfg_.room_id;
  pub.source_description = source_.source->describe();
  pub.gating_region = cfg_.gate_region;
  pub.gating_quantity = quantity_name(cfg_.pipeline.gate.quantity);
  pub.region_names = region_names;
  pub.version = identity_.version;
  pub.secured = identity_.secured;
  pub.frame_period_ns = frame_period_ns_;
  // Twice the frame timeout: on a live source a decision normally reaches the publisher within
  // milliseconds of its frame; later than this, the daemon was suspended with decisions queued.
  if (!replay_)
    pub.stale_after_ns =
        2 * static_cast<std::int64_t>(cfg_.frame_timeout_periods * static_cast<double>(frame_period_ns_));
  pub.status_period_ns = static_cast<std::int64_t>(cfg_.status_period_ms) * 1'000'000;
  pub.record = recording_on_ ? record_ring_.get() : nullptr;
  pub.wait_for_recorder = replay_;
  pub.recording_file = recording_path_;
  pub.supervisor = &supervisor_;

  ProcessingOptions& proc = processing_options_;
  proc.realtime = cfg_.realtime;
  proc.rt_priority = cfg_.rt_priority;
  proc.frame_period_ns = frame_period_ns_;
  proc.frame_timeout_periods = cfg_.frame_timeout_periods;
  proc.snapshot_every_frames =
      static_cast<std::uint64_t>(std::max(1.0, cfg_.couch_check_period_s * source_.source->frame_rate_hz()));
  proc.replay = replay_;
  proc.record_frames = recording_on_ ? record_frames_.get() : nullptr;
  proc.audit_required = cfg_.recording.audit_required;
  proc.limits = cfg_.limits;
  proc.command_records = recording_on_ ? processing_command_records_.get() : nullptr;
  proc.recorded_commands = recorded_.commands.empty() ? nullptr : &recorded_.commands;

  CommandLoopOptions& cmd = command_options_;
  cmd.context.room_id = cfg_.room_id;
  cmd.context.region_names = region_names;
  cmd.context.window_unit = cfg_.pipeline.gate.window_unit;
  cmd.context.hysteresis = cfg_.pipeline.gate.hysteresis;
  cmd.context.limits = cfg_.limits;
  cmd.context.rate_per_s = cfg_.command_rate_per_s;
  cmd.context.burst = cfg_.command_burst;
  cmd.initial_state = snapshot_gate_state(*pipeline_, state_.armed.load());
  cmd.records = recording_on_ ? refused_command_records_.get() : nullptr;

  AcquisitionOptions& acq = acquisition_options_;
  acq.realtime = cfg_.realtime;
  acq.rt_priority = cfg_.rt_priority;
  acq.read_timeout_ns = 2 * frame_period_ns_;
  acq.wait_for_free_slot = replay_;  // a recorded session can wait; a camera cannot
  acq.reopen = !replay_;
  acq.lost_after_ns =
      std::max<std::int64_t>(static_cast<std::int64_t>(cfg_.source_lost_after_ms) * 1'000'000, 3 * frame_period_ns_);
}

// Every loop's heartbeat under supervision, from now on (before the loops start).
void GatingDaemon::watch_loops() {
  const WatchTimeouts t = watch_timeouts(frame_period_ns_);
  const std::int64_t now = monotonic_ns();
  for (auto* beat : {&state_.acquisition, &state_.processing, &state_.publisher, &state_.commands, &state_.recorder,
                     &state_.couch_check})
    beat->beat(now);
  supervisor_.watch(WatchedThread::kAcquisition, state_.acquisition, t.acquisition_ns);
  supervisor_.watch(WatchedThread::kProcessing, state_.processing, t.processing_ns);
  supervisor_.watch(WatchedThread::kPublisher, state_.publisher, t.publisher_ns);
  supervisor_.watch(WatchedThread::kCommands, state_.commands, t.commands_ns);
  if (recording_on_) supervisor_.watch(WatchedThread::kRecorder, state_.recorder, t.recorder_ns);
  if (couch_check_on_) supervisor_.watch(WatchedThread::kCouchCheck, state_.couch_check, t.couch_check_ns);
}

void GatingDaemon::add_loop(const char* name, LoopThread::Body body) {
  loops_.push_back(std::make_unique<LoopThread>(name, std::move(body), state_.loop_failed));
  loops_.back()->start();
}

// Consumers before producers, so that nothing handed over waits for a loop to start.
void GatingDaemon::start() {
  watch_loops();
  if (recording_on_)
    add_loop("recorder", [this](std::stop_token stop) {
      run_recorder(record_sink_.get(), *record_ring_, record_frames_.get(), state_, recorder_options_, stop);
    });
  add_loop("publisher", [this](std::stop_token stop) {
    run_publisher(stop, participant_, *results_, *timings_, state_, health_, publisher_options_);
  });
  add_loop("commands", [this](std::stop_token stop) {
    run_commands(stop, participant_, *command_channel_, state_, command_options_);
  });
  if (couch_check_on_) {
    if (replay_) spdlog::info("replay with the live couch re-check (decisions depend on its timing)");
    add_loop("couch re-check", [this](std::stop_token stop) {
      run_couch_check(stop, *couch_monitor_, *snapshots_, state_, cfg_.couch_check_misses);
    });
  }
  add_loop("processing", [this](std::stop_token stop) {
    run_processing(stop, *pipeline_, *frames_, *results_, *timings_, *snapshots_, *command_channel_, state_,
                   processing_options_);
  });
  add_loop("acquisition", [this](std::stop_token stop) {
    run_acquisition(stop, *source_.source, *frames_, state_, acquisition_options_);
  });
}

// In the order of the data: each loop has stopped before the one it feeds is told to, so
// the publisher publishes every decision processing made, then its HOLD, and the recorder
// records all of them.
void GatingDaemon::stop() {
  for (auto it = loops_.rbegin(); it != loops_.rend(); ++it) (*it)->stop();
}

void GatingDaemon::log_totals() const {
  const SharedState& s = state_;
  spdlog::info(
      "stopped: {} frames received, {} dropped, {} processed, {} decisions published ({} without a frame), "
      "{} results dropped, {} frames decided late (processing_overrun)",
      s.frames_received.load(), s.frames_dropped.load(), s.frames_processed.load(), s.decisions_published.load(),
      s.missing_frame_decisions.load(), s.results_dropped.load(), s.overruns.load());
  spdlog::info(
      "commands: {} received, {} accepted, {} refused, {} dropped by the rate limit; {} for other rooms ignored",
      s.commands_received.load(), s.commands_accepted.load(), s.commands_refused.load(), s.commands_rate_limited.load(),
      s.commands_other_room.load());
  if (recording_on_)
    spdlog::info(
        "recording: {} decisions and {} frames recorded to {}; {} decisions, {} frames and {} commands not recorded, "
        "{} bytes, {} recorder faults",
        s.decisions_recorded.load(), s.frames_recorded.load(), recording_path_.empty() ? "(no file)" : recording_path_,
        s.decisions_not_recorded.load(), s.frames_not_recorded.load(), s.command_records_lost.load(),
        s.recording_bytes.load(), s.recorder_faults.load());
  if (const ReplaySource* replay = source_.replay) {
    for (const auto& issue : replay->issues())
      spdlog::warn("replay: {} at byte {}: {}", cfg_.replay_file, issue.offset, issue.message);
    spdlog::info("replay: {} frames in {} passes", replay->frames_delivered(), replay->loops_completed());
  }
}

}  // namespace respgate
