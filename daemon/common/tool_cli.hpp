#pragma once
// The command-line conventions every respgate tool follows: --version prints "<tool> <version>"
// and exits 0; --help ends with the exit status table (exit_codes.hpp); and every
// command-line error, CLI11's own included (which would exit 105, 106, 109, ...), exits 64.
#include <CLI/CLI.hpp>

#include "daemon/common/exit_codes.hpp"
#include "daemon/common/version.hpp"

#include <string>

namespace respgate::cli {

// Adds --version and the exit status epilogue to a tool's top-level CLI::App.
inline void add_tool_conventions(CLI::App& app, const std::string& tool) {
  app.set_version_flag("--version", tool + " " + kVersion, "Print the tool's name and version and exit");
  app.footer(exit_code::kExitStatusHelp);
}

// Parses argv. Returns -1 to go on, else the exit status: kSuccess after --help or --version
// (printed), kUsage after a command-line error (printed with CLI11's message).
inline int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? exit_code::kSuccess : exit_code::kUsage;
  }
  return -1;
}

}  // namespace respgate::cli
