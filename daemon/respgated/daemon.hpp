#pragma once
// The gating daemon as the architecture draws it: the frame source, the rings and pools
// between the loops, the loops themselves (each a LoopThread) and their supervision, built
// from the configuration and the opened source:
//
//   acquisition (RT) -> [frame pool] -> processing (RT) -> [result ring] -> publisher -> DDS
//   DDS Command -> commands -> [command rings] -> processing (between frames) -> [outcome
//   ring] -> commands -> DDS CommandAck
//   publisher -> [record ring] -> recorder -> session file; processing -> [record frame
//   pool] -> recorder (frames, when recorded); processing -> [snapshot pool] -> couch check
//
// Everything is allocated by the constructor; start() starts the loops, consumers before
// producers; stop() stops them in the order of the data, each joined before the next is told
// (the acquisition first, the recorder last, so that it records the publisher's last HOLD).
// The destructor stops them too: an exception never leaves a loop running on freed memory.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "core/scene/couch_monitor.hpp"
#include "daemon/respgated/acquisition_loop.hpp"
#include "daemon/respgated/command_loop.hpp"
#include "daemon/respgated/config.hpp"
#include "daemon/respgated/loop_thread.hpp"
#include "daemon/respgated/processing_loop.hpp"
#include "daemon/respgated/publisher_loop.hpp"
#include "daemon/respgated/recorded_commands.hpp"
#include "daemon/respgated/recorder_loop.hpp"
#include "daemon/respgated/shared_state.hpp"
#include "daemon/respgated/supervision.hpp"
#include "drivers/frame_source.hpp"
#include "drivers/replay/replay_source.hpp"
#include "ipc/participant.hpp"

namespace respgate {

// The configured source, by its type: the replay's end-of-run report needs the ReplaySource.
struct ConfiguredSource {
  std::unique_ptr<FrameSource> source;
  ReplaySource* replay = nullptr;  // the same object when source.kind = replay, else null
};
// Opens the configured source; throws (drivers/: the path or device and the cause) when it
// cannot be opened. Its camera is then checked against the configuration
// (check_config_for_camera) before the daemon is built on it.
ConfiguredSource make_source(const DaemonConfig& cfg);

// The session file's header for this source (created now), with the camera model the pipeline
// uses (camera_model(): camera.intrinsics_file's, else the source's). Throws std::runtime_error naming
// the source and the problem when the writer would refuse it (a non-finite number in its camera
// model, say): such a source is refused at start, not when recording begins.
recording::SessionHeader session_header(const DaemonConfig& cfg, const FrameSource& source, const std::string& version);

// Where the session is recorded: recording.directory, or systemd's StateDirectory=/sessions;
// empty: nowhere.
std::string recording_directory(const DaemonConfig& cfg);

struct DaemonIdentity {
  std::string version;   // respgated's build version
  bool secured = false;  // the participant runs with DDS Security
  // The effective configuration and its SHA-256 (effective_config.hpp), for the session header.
  std::string config_toml, config_sha256;
};

class GatingDaemon {
 public:
  // source: make_source(cfg), its camera checked against cfg. Throws std::runtime_error naming
  // the source when its camera cannot be described in a session header (a non-finite number).
  GatingDaemon(const DaemonConfig& cfg, ConfiguredSource source, ipc::Participant& participant,
               const DaemonIdentity& identity);
  ~GatingDaemon();
  GatingDaemon(const GatingDaemon&) = delete;
  GatingDaemon& operator=(const GatingDaemon&) = delete;

  void start();
  void stop();
  // The totals of the run, logged once after stop().
  void log_totals() const;

  [[nodiscard]] SharedState& state() { return state_; }
  [[nodiscard]] const PublisherHealth& health() const { return health_; }
  [[nodiscard]] const ThreadSupervisor& supervisor() const { return supervisor_; }
  [[nodiscard]] std::int64_t frame_period_ns() const { return frame_period_ns_; }

 private:
  void build_recording();
  void build_rotation(const std::string& dir);
  void build_options();
  void watch_loops();
  void add_loop(const char* name, LoopThread::Body body);

  const DaemonConfig cfg_;
  ipc::Participant& participant_;
  const DaemonIdentity identity_;
  ConfiguredSource source_;
  const bool replay_;
  const std::int64_t frame_period_ns_;

  std::unique_ptr<Pipeline> pipeline_;
  std::unique_ptr<DaemonFramePool> frames_;
  std::unique_ptr<ResultRing> results_;
  std::unique_ptr<TimingRing> timings_;
  std::unique_ptr<SnapshotPool> snapshots_;
  std::unique_ptr<CouchMonitor> couch_monitor_;
  std::unique_ptr<CommandChannel> command_channel_;
  std::unique_ptr<CommandRecordRing> processing_command_records_, refused_command_records_;
  std::unique_ptr<RecordDecisionRing> record_ring_;
  std::unique_ptr<RecordFramePool> record_frames_;
  std::unique_ptr<RecordSink> record_sink_;
  std::string recording_path_;
  bool recording_on_ = false;
  RecordedCommands recorded_;

  SharedState state_;
  PublisherHealth health_;
  ThreadSupervisor supervisor_;
  AcquisitionOptions acquisition_options_;
  ProcessingOptions processing_options_;
  PublisherOptions publisher_options_;
  CommandLoopOptions command_options_;
  RecorderOptions recorder_options_;
  bool couch_check_on_ = false;

  // Last: destroyed (stopped) before everything they work on.
  std::vector<std::unique_ptr<LoopThread>> loops_;  // in start order
};

}  // namespace respgate
