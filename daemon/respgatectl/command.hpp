#pragma once
// How respgatectl's subcommands plug into main.cpp. A subcommand is one source file that
// defines one add_<name>_command function: it adds its CLI11 subcommand (with its own
// options) and returns what to run when that subcommand is chosen. main.cpp lists these
// functions in kCommands; nothing else needs to know about a new command.
#include <dds/dds.h>

#include <CLI/CLI.hpp>

#include "daemon/common/cli_checks.hpp"
#include "daemon/common/dds_domain.hpp"

#include <functional>
#include <stdexcept>
#include <string>

namespace respgate::ctl {

// Options shared by all subcommands (given before the subcommand name).
struct GlobalOptions {
  std::string room = "room1";
  int domain = cli::kDomainNotGiven;  // --domain; else RESPGATE_DDS_DOMAIN (dds_domain.hpp)
};

// A bad configuration found while running a command (RESPGATE_DDS_DOMAIN): exit status 78.
struct ConfigurationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs the chosen subcommand; returns the process exit status (daemon/common/exit_codes.hpp).
using RunCommand = std::function<int(const GlobalOptions&)>;

struct Command {
  CLI::App* app;   // the subcommand, owned by the parent CLI::App
  RunCommand run;  // may capture the subcommand's own option storage
};

Command add_monitor_command(CLI::App& parent);
Command add_status_command(CLI::App& parent);
// The operator commands, in commands.cpp: one DDS Command each, answered by a CommandAck.
Command add_arm_command(CLI::App& parent);
Command add_disarm_command(CLI::App& parent);
Command add_set_window_command(CLI::App& parent);
Command add_set_phase_window_command(CLI::App& parent);
Command add_set_surrogate_command(CLI::App& parent);
Command add_reset_baseline_command(CLI::App& parent);
Command add_set_breath_hold_window_command(CLI::App& parent);
Command add_set_breath_hold_reference_command(CLI::App& parent);
// replay.cpp: offline replay of a session file, no DDS.
Command add_replay_command(CLI::App& parent);
// export.cpp: a session file's signals and beam states as CSV or VXP, no DDS.
Command add_export_command(CLI::App& parent);
// devices.cpp: the USB video cameras attached here, no DDS.
Command add_devices_command(CLI::App& parent);

}  // namespace respgate::ctl
