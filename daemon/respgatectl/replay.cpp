// respgatectl replay FILE [--csv OUT] [--config TOML] [--loops N] [--disarmed]
// Runs a recorded session through the same pipeline and gate as respgated,
// offline and as fast as the machine goes, and writes one CSV row per frame (replay_csv.hpp).
// The configuration is the one the session ran with (its header's config_toml); --config FILE
// overrides it and says so; a file without one (an older file, another writer's) replays with
// the daemon's defaults and says so. The gate is armed from the
// first frame unless --disarmed: respgated started with --replay FILE --arm-at-start publishes
// exactly these decisions. A file recorded by respgated holds its operator commands and the
// arming it started with: the replay starts as the session did and re-applies every command the
// session accepted before the frame it preceded (--disarmed: never armed, whatever the file
// says). Problems in the file are reported on stderr with their byte offsets.
// Exit status: 0 replayed, 78 a bad --config, 1 the file (or the CSV) unusable or no frame.
#include "command.hpp"
#include "replay_csv.hpp"
#include "replay_progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "core/pipeline/pipeline.hpp"
#include "daemon/common/exit_codes.hpp"
#include "daemon/respgated/config.hpp"
#include "daemon/respgated/effective_config.hpp"
#include "daemon/respgated/recorded_commands.hpp"
#include "drivers/replay/replay_source.hpp"

namespace respgate::ctl {

namespace {

struct ReplayCommandOptions {
  std::string file;
  std::string csv;
  std::string config;
  int loops = 1;
  bool disarmed = false;
};

// The configuration to replay with: --config FILE, else the session header's (checked against
// its digest), else the daemon's defaults; origin names it in messages. Which one is said on
// stderr whenever it is not the session's own.
ConfigResult replay_config(const ReplayCommandOptions& o, const recording::SessionHeader& header, std::string& origin) {
  const bool recorded = !header.config_toml.empty();
  if (!o.config.empty()) {
    origin = o.config;
    std::cerr << "respgatectl replay: configuration from " << o.config
              << (recorded ? ", not the one the session ran with (--config)" : "") << '\n';
    return load_config_file(o.config);
  }
  if (!recorded) {
    origin = "<built-in>";
    std::cerr << "respgatectl replay: " << o.file
              << " does not hold the configuration it ran with (an older file?): replaying with the defaults\n";
    return parse_config("", origin);
  }
  origin = o.file + " (its session header's configuration)";
  ConfigResult result = parse_config(header.config_toml, origin);
  if (!header.config_sha256.empty() && sha256_hex(header.config_toml) != header.config_sha256)
    result.errors.push_back({"config_sha256", "the header's configuration does not match its digest " +
                                                  header.config_sha256 + " (give one with --config FILE)"});
  return result;
}

// The share of the replay done: passes completed and the position in the current one.
double done_share(const ReplaySource& source, std::uint64_t file_bytes, int loops) {
  const double pass =
      file_bytes > 0 ? static_cast<double>(source.pass_position_bytes()) / static_cast<double>(file_bytes) : 0.0;
  return (source.loops_completed() + std::min(1.0, pass)) / std::max(1, loops);
}

int run_replay(const ReplayCommandOptions& o) {
  ReplayOptions replay;
  replay.path = o.file;
  replay.realtime_pacing = false;
  replay.loops = o.loops;
  ReplaySource source(replay);  // throws with the path and offset when the file is unusable
  std::string origin;
  ConfigResult loaded = replay_config(o, source.header(), origin);
  if (!loaded.ok()) {
    std::cerr << loaded.describe_errors(origin);
    // A file of another version, or naming files this machine does not have.
    if (o.config.empty() && !source.header().config_toml.empty())
      std::cerr << "respgatectl replay: the session's configuration cannot be used here; give one with --config FILE\n";
    return exit_code::kConfig;
  }
  const DaemonConfig& cfg = loaded.config;
  if (const std::vector<ConfigError> refused = check_config_for_camera(cfg, source.intrinsics()); !refused.empty()) {
    for (const ConfigError& error : refused)
      std::cerr << origin << ": " << error.key << ": " << error.message << " (" << o.file << ")\n";
    return exit_code::kConfig;
  }
  // As respgated's pipeline: camera.intrinsics_file's model, else the file's header's.
  const CameraIntrinsics camera = camera_model(cfg, source.intrinsics());

  std::unique_ptr<std::FILE, int (*)(std::FILE*)> out(nullptr, std::fclose);
  if (!o.csv.empty()) {
    out.reset(o.csv == "-" ? stdout : std::fopen(o.csv.c_str(), "w"));
    if (!out) {
      std::cerr << "respgatectl replay: cannot write \"" << o.csv << "\"\n";
      return exit_code::kRefused;
    }
    if (o.csv == "-") out.get_deleter() = [](std::FILE*) { return 0; };
  }
  std::vector<std::string> regions = layout_region_names(cfg.pipeline.segmentation.layout);
  ReplayCsvWriter csv(out.get(), regions, source.truth_channels());
  if (out) csv.write_header();

  const RecordedCommands recorded = read_recorded_commands(o.file, regions);
  for (const auto& problem : recorded.problems) std::cerr << o.file << ": " << problem << '\n';
  std::atomic<bool> armed{!o.disarmed && recorded.armed_at_start.value_or(true)};
  std::size_t next_command = 0, commands_applied = 0;

  Pipeline pipeline(camera, cfg.pipeline);
  Frame frame;
  frame.resize(source.intrinsics().width, source.intrinsics().height);
  FrameResult result;
  std::uint64_t frames = 0, beam_on = 0;
  const auto start = std::chrono::steady_clock::now();
  std::error_code size_error;
  const std::uint64_t file_bytes = std::filesystem::file_size(o.file, size_error);
  ReplayProgress progress(stderr, ::isatty(STDERR_FILENO) == 1);
  while (true) {
    const ReadStatus status = source.read(frame, std::chrono::seconds(1));
    if (status == ReadStatus::kEnd) break;
    if (status != ReadStatus::kFrame) continue;  // cannot happen without pacing
    if (source.loops_completed() == 0)           // the file's commands belong to its own frames: the first pass
      commands_applied += apply_recorded_commands(recorded.commands, next_command, frame.seq, pipeline, armed);
    if (o.disarmed) armed = false;
    pipeline.process(frame, armed.load(), 0, result);
    ++frames;
    beam_on += result.beam_enable ? 1 : 0;
    if (out) csv.write_row(result, pipeline.gate_config());
    progress.update(done_share(source, size_error ? 0 : file_bytes, o.loops), frames);
  }
  progress.finish();
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const auto& issue : source.issues())
    std::cerr << o.file << ": byte " << issue.offset << ": " << issue.message << '\n';
  std::fprintf(stderr, "replayed %llu frames (%dx%d, %d passes) in %.2f s: %.0f frames/s; beam on in %llu frames\n",
               static_cast<unsigned long long>(frames), source.intrinsics().width, source.intrinsics().height,
               source.loops_completed(), elapsed_s, elapsed_s > 0 ? static_cast<double>(frames) / elapsed_s : 0.0,
               static_cast<unsigned long long>(beam_on));
  if (!recorded.commands.empty())
    std::fprintf(stderr, "re-applied %zu of %zu recorded commands\n", commands_applied, recorded.commands.size());
  if (out && std::fflush(out.get()) != 0) {
    std::cerr << "respgatectl replay: writing \"" << o.csv << "\" failed\n";
    return exit_code::kRefused;
  }
  return frames > 0 ? exit_code::kSuccess : exit_code::kRefused;
}

}  // namespace

Command add_replay_command(CLI::App& parent) {
  auto options = std::make_shared<ReplayCommandOptions>();
  CLI::App* app = parent.add_subcommand("replay", "Replay a session file offline through the pipeline and gate");
  app->add_option("file", options->file, "Session file (.rgrec)")->required()->check(CLI::ExistingFile);
  app->add_option("--csv", options->csv, "Write one row per frame to this CSV file (- for standard output)");
  app->add_option("-c,--config", options->config,
                  "respgated configuration (default: the one the session ran with, from its header; the daemon's "
                  "defaults for a file without one)");
  app->add_option("--loops", options->loops, "Play the file this many times, time continuing (0 is refused here)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::Positive);
  app->add_flag("--disarmed", options->disarmed, "Do not arm the gate (every decision holds with not_armed)");
  return {app, [options](const GlobalOptions&) { return run_replay(*options); }};
}

}  // namespace respgate::ctl
