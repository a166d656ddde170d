#include "daemon/respgated/command_line.hpp"

#include <CLI/CLI.hpp>

#include "daemon/common/cli_checks.hpp"
#include "daemon/common/tool_cli.hpp"
#include "daemon/respgated/daemon.hpp"

namespace respgate {

int parse_command_line(int argc, char** argv, CommandLine& cl) {
  CLI::App app{"respgated: markerless respiratory gating from a Time-of-Flight camera"};
  app.add_option("-c,--config", cl.config_path, "TOML configuration file (default: the built-in configuration)");
  app.add_option("--domain", cl.domain,
                 "DDS domain id (default: dds.domain_id, else $RESPGATE_DDS_DOMAIN, else Cyclone's default domain)")
      ->check(cli::Finite)
      ->check(cli::InRange(0, 230));
  app.add_option("--duration", cl.duration_s, "Stop after this many seconds (0: run until SIGINT/SIGTERM)")
      ->check(cli::Finite)
      ->check(cli::NonNegative);
  app.add_flag("--print-config", cl.print_config,
               "Print the configuration as TOML and exit: every key with its default and documentation; with -c "
               "FILE, the effective configuration (the file's values over the defaults)");
  app.add_flag("--check-config", cl.check_only, "Validate the configuration and exit");
  app.add_flag("--arm-at-start", cl.arm_at_start, "Start armed (simulated or replayed source only: demos and tests)");
  app.add_flag(
      "--require-security", cl.require_security,
      "Refuse to start without DDS Security (exit 77) unless security.development_setup = true (the systemd unit)");
  app.add_option("--replay", cl.replay_file, "Run a recorded session file instead of the configured source");
  app.add_flag("--replay-fast", cl.replay_fast, "With --replay: as fast as processing goes, not at the recorded pace");
  app.add_flag("--replay-couch-check", cl.replay_couch_check,
               "With --replay: run the live couch re-check too (QA; daemon.replay_couch_check)");
  app.add_option("--replay-loops", cl.replay_loops, "With --replay: play the file this many times (0: for ever)")
      ->check(cli::Finite)
      ->check(cli::NonNegative);
  app.add_option("--record-dir", cl.record_dir, "Record the session into this directory (recording.directory)");
  app.add_flag("--skip-duplicate-check", cl.skip_duplicate_check,
               "Tests only: start without looking for another respgated of the room, neither the lock file nor over "
               "DDS (simulated or replayed source only)");
  cli::add_tool_conventions(app, "respgated");
  return cli::parse_command_line(app, argc, argv);
}

ConfigResult load_daemon_config(const CommandLine& cl) {
  ConfigResult loaded = cl.config_path.empty() ? parse_config("", "<built-in>") : load_config_file(cl.config_path);
  if (!loaded.ok()) return loaded;
  DaemonConfig& c = loaded.config;
  if (!cl.replay_file.empty()) {
    c.source_kind = SourceKind::kReplay;
    c.replay_file = cl.replay_file;
    if (cl.replay_fast) c.replay_realtime_pacing = false;
    if (cl.replay_loops >= 0) c.replay_loops = cl.replay_loops;
    if (cl.replay_couch_check) c.replay_couch_check = true;
  } else if (cl.replay_fast || cl.replay_loops >= 0 || cl.replay_couch_check) {
    const char* given = cl.replay_fast         ? "--replay-fast"
                        : cl.replay_loops >= 0 ? "--replay-loops"
                                               : "--replay-couch-check";
    loaded.errors.push_back({given, "needs --replay FILE"});
    return loaded;
  }
  if (!cl.record_dir.empty()) c.recording.directory = cl.record_dir;
  // Audit mode without anywhere to record would hold for ever: refuse it now.
  if (c.recording.audit_required && recording_directory(c).empty()) {
    loaded.errors.push_back({"recording.audit_required", "needs recording.directory (or systemd's StateDirectory=)"});
    return loaded;
  }
  if (cl.arm_at_start) {
    if (!is_test_source(c.source_kind)) {
      loaded.errors.push_back({"--arm-at-start", "allowed only with the simulated or replayed source"});
      return loaded;
    }
    c.arm_at_start = true;
  }
  if (cl.skip_duplicate_check && !is_test_source(c.source_kind))
    loaded.errors.push_back({"--skip-duplicate-check", "allowed only with the simulated or replayed source"});
  return loaded;
}

bool only_command_line_errors(const ConfigResult& loaded) {
  if (loaded.errors.empty()) return false;
  for (const ConfigError& e : loaded.errors)
    if (e.key.rfind("--", 0) != 0) return false;
  return true;
}

}  // namespace respgate
