#pragma once
// respgated's command line and the configuration it makes: the TOML file (or the built-in
// one) with the options that override it applied, and the combinations refused that would
// be unsafe (arming at start or skipping the duplicate check with a real camera, audit mode
// with nowhere to record).
#include <string>

#include "daemon/respgated/config.hpp"

namespace respgate {

struct CommandLine {
  std::string config_path;  // empty: the built-in configuration
  double duration_s = 0.0;  // 0: until SIGINT/SIGTERM
  bool print_config = false, check_only = false, arm_at_start = false, require_security = false;
  bool skip_duplicate_check = false;
  std::string replay_file, record_dir;
  bool replay_fast = false, replay_couch_check = false;
  int replay_loops = -1;  // -1: as configured
  int domain = -1;        // -1: not given (cli::kDomainNotGiven; the precedence: dds_domain.hpp)
};

// Parses argv; returns -1 to go on, or the exit status (0 after --help or --version, 64 after
// a command-line error, already printed).
int parse_command_line(int argc, char** argv, CommandLine& out);

// The configuration file with the command line's overrides, validated. An option refused
// (alone, or with this configuration) is an error keyed by the option's name ("--arm-at-start").
ConfigResult load_daemon_config(const CommandLine& cl);

// True when every error is an option's (exit 64, usage), not the configuration's (exit 78).
bool only_command_line_errors(const ConfigResult& loaded);

}  // namespace respgate
