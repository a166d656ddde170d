// respgatectl: the operator's and physicist's tool for a running respgated.
//   respgatectl [--room ID] [--domain N] <command> [command options]
// Commands live in one file each (see command.hpp); add a new one to kCommands.
// Exit status: daemon/common/exit_codes.hpp (docs/tools.md).
#include "command.hpp"

#include "daemon/common/exit_codes.hpp"
#include "daemon/common/tool_cli.hpp"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <vector>

namespace {

using AddCommand = respgate::ctl::Command (*)(CLI::App&);

// Order here is the order of `respgatectl --help`.
constexpr AddCommand kCommands[] = {
    respgate::ctl::add_monitor_command, respgate::ctl::add_status_command,
    // The operator commands (DDS Command, answered by a CommandAck).
    respgate::ctl::add_arm_command, respgate::ctl::add_disarm_command, respgate::ctl::add_set_window_command,
    respgate::ctl::add_set_phase_window_command, respgate::ctl::add_set_surrogate_command,
    respgate::ctl::add_reset_baseline_command, respgate::ctl::add_set_breath_hold_window_command,
    respgate::ctl::add_set_breath_hold_reference_command,
    respgate::ctl::add_replay_command,   // offline, no DDS
    respgate::ctl::add_export_command,   // offline, no DDS
    respgate::ctl::add_devices_command,  // the USB cameras attached here, no DDS
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"respgatectl: monitor, query and command respgated, the respiratory gating daemon"};
  respgate::ctl::GlobalOptions globals;
  app.add_option("--room", globals.room, "treatment room (DDS key room_id)")->capture_default_str();
  app.add_option("--domain", globals.domain,
                 "DDS domain id (default: $RESPGATE_DDS_DOMAIN, else Cyclone's default domain)")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(0, 230));
  app.require_subcommand(1);

  std::vector<respgate::ctl::Command> commands;
  for (AddCommand add : kCommands) commands.push_back(add(app));

  respgate::cli::add_tool_conventions(app, "respgatectl");
  if (const int exit_status = respgate::cli::parse_command_line(app, argc, argv); exit_status >= 0) return exit_status;

  namespace exit_code = respgate::exit_code;
  try {
    for (const auto& command : commands) {
      if (command.app->parsed()) return command.run(globals);
    }
  } catch (const respgate::ctl::ConfigurationError& e) {
    std::cerr << "respgatectl: configuration error: " << e.what() << '\n';
    return exit_code::kConfig;
  } catch (const std::exception& e) {
    std::cerr << "respgatectl: error: " << e.what() << '\n';
    return exit_code::kRefused;
  }
  return exit_code::kUsage;  // unreachable: require_subcommand(1)
}
