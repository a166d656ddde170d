#pragma once
// The commands a recorded session applied, read back from its file for a replay: the EVENT
// records of kind "command" that processing accepted (with the frame before which it applied
// each), and the arming the session started with (session_start.armed). Both replays
// (`respgatectl replay`, `respgated --replay`) re-apply them before the same frames, so a
// session whose window or surrogate was changed by command replays decision for decision.
// A file without them (an older recording, a phantom session) has none: the replay then
// behaves as it always did.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "daemon/respgated/commands.hpp"

namespace respgate {

struct ScheduledCommand {
  std::uint64_t before_seq = 0;  // applied just before the first frame with seq >= this
  GateCommand command;
};

struct RecordedCommands {
  std::optional<bool> armed_at_start;      // from session_start; none in older files
  std::vector<ScheduledCommand> commands;  // in the order they were applied
  std::vector<std::string> problems;       // command events that cannot be re-applied, and why
};

// region_names: the replay's layout (the configuration's), to resolve set_surrogate's region.
// Throws std::runtime_error when the file cannot be opened or read.
RecordedCommands read_recorded_commands(const std::string& path, const std::vector<std::string>& region_names);

// Applies, in order, every scheduled command due before a frame of this seq (next: the index of
// the first not applied yet). The replay's own gate decides nothing about them: the recorded
// session accepted them. Returns how many were applied. No allocation.
class Pipeline;
std::size_t apply_recorded_commands(const std::vector<ScheduledCommand>& commands, std::size_t& next, std::uint64_t seq,
                                    Pipeline& pipeline, std::atomic<bool>& armed);

}  // namespace respgate
