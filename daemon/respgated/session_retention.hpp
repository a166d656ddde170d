#pragma once
// Retention of the session files (recording.max_total_gb): when the session files (*.rgrec)
// in the recording directory take more than the limit, the oldest are deleted first (by
// modification time, then by name), never the file being written. Runs on the recorder
// thread, never on the real-time path.
#include <cstdint>
#include <string>
#include <vector>

namespace respgate {

struct RetentionPass {
  std::uint64_t total_bytes = 0;     // of the session files before the pass
  std::vector<std::string> deleted;  // paths, oldest first
  std::vector<std::string> errors;   // what could not be listed or deleted
};

// Deletes the oldest session files in directory until their total is at most max_total_bytes
// (0: unlimited, nothing is deleted), never current_path. A warning is logged before the first
// deletion, and each deletion is logged.
RetentionPass enforce_retention(const std::string& directory, std::uint64_t max_total_bytes,
                                const std::string& current_path);

}  // namespace respgate
