#pragma once
// Ctrl-C / SIGTERM for long-running commands: the handler only sets a flag, the command's
// loop polls it (its DDS waits are short) and ends cleanly.
namespace respgate::ctl {

void install_stop_handlers();  // SIGINT and SIGTERM
bool stop_requested();

}  // namespace respgate::ctl
