#pragma once
// The exit status of every respgate tool (respgated, respgatectl, respgate-linac,
// respgate-calibrate): one meaning per code, the same in all four, listed in each tool's --help
// (kExitStatusHelp) and in docs/tools.md. Scripts and systemd units rely on these numbers; the
// codes above 2 are those of sysexits.h, and the systemd units' RestartPreventExitStatus
// names them (restarting would not help).
namespace respgate::exit_code {

inline constexpr int kSuccess = 0;
// The daemon refused the command, a check failed, or the tool failed at run time.
inline constexpr int kRefused = 1;
// No answer: no daemon answered in time, or a device is not reachable.
inline constexpr int kNoAnswer = 2;
// A command-line error (EX_USAGE), CLI11's own parse errors included.
inline constexpr int kUsage = 64;
// The room is served already by another respgated (EX_UNAVAILABLE; respgated only).
inline constexpr int kRoomServed = 69;
// DDS Security is required but the participant runs without it (EX_NOPERM).
inline constexpr int kUnsecured = 77;
// A bad configuration: a configuration file, or RESPGATE_DDS_DOMAIN (EX_CONFIG).
inline constexpr int kConfig = 78;

// The "Exit status:" epilogue of every tool's --help: the same words in all of them.
inline constexpr const char* kExitStatusHelp =
    "Exit status:\n"
    "  0   success\n"
    "  1   refused: the daemon refused the command, a check failed, or a failure at run time\n"
    "  2   no answer: no daemon answered in time, or a device is not reachable\n"
    "  64  usage: an error on the command line\n"
    "  69  the room is served already by another respgated (respgated)\n"
    "  77  DDS Security required but not in use (respgated, respgate-linac)\n"
    "  78  configuration: a bad configuration file or RESPGATE_DDS_DOMAIN\n";

}  // namespace respgate::exit_code
