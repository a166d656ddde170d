#include "daemon/respgated/session_retention.hpp"

#include <algorithm>
#include <filesystem>

#include <spdlog/spdlog.h>

namespace respgate {

namespace {

struct SessionFile {
  std::filesystem::path path;
  std::filesystem::file_time_type modified;
  std::uint64_t bytes = 0;
};

std::vector<SessionFile> list_session_files(const std::string& directory, std::vector<std::string>& errors) {
  std::vector<SessionFile> files;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(directory, ec), end; !ec && it != end; it.increment(ec)) {
    const std::filesystem::directory_entry& entry = *it;
    std::error_code entry_ec;
    if (entry.path().extension() != ".rgrec" || !entry.is_regular_file(entry_ec)) continue;
    SessionFile f{entry.path(), entry.last_write_time(entry_ec), 0};
    if (!entry_ec) f.bytes = entry.file_size(entry_ec);
    if (entry_ec) {
      errors.push_back(entry.path().string() + ": " + entry_ec.message());
      continue;
    }
    files.push_back(std::move(f));
  }
  if (ec) errors.push_back("cannot list \"" + directory + "\": " + ec.message());
  std::sort(files.begin(), files.end(), [](const SessionFile& a, const SessionFile& b) {
    return a.modified != b.modified ? a.modified < b.modified : a.path < b.path;
  });
  return files;
}

double gb(std::uint64_t bytes) { return static_cast<double>(bytes) / 1e9; }

}  // namespace

RetentionPass enforce_retention(const std::string& directory, std::uint64_t max_total_bytes,
                                const std::string& current_path) {
  RetentionPass pass;
  if (max_total_bytes == 0) return pass;
  const std::vector<SessionFile> files = list_session_files(directory, pass.errors);
  for (const SessionFile& f : files) pass.total_bytes += f.bytes;
  std::uint64_t total = pass.total_bytes;
  std::error_code ec;
  const std::filesystem::path current = std::filesystem::weakly_canonical(current_path, ec);
  if (ec) {  // without the current file's identity nothing can be deleted safely
    pass.errors.push_back("cannot resolve the current file \"" + current_path + "\": " + ec.message() +
                          "; nothing deleted");
    for (const std::string& error : pass.errors) spdlog::error("recording: retention: {}", error);
    return pass;
  }
  for (const SessionFile& f : files) {
    if (total <= max_total_bytes) break;
    std::error_code same_ec;
    if (std::filesystem::weakly_canonical(f.path, same_ec) == current) continue;  // never the file being written
    if (pass.deleted.empty())
      spdlog::warn(
          "recording: the session files in {} take {:.6f} GB, more than recording.max_total_gb = {:.6f}: deleting "
          "the oldest first (never the current file)",
          directory, gb(total), gb(max_total_bytes));
    std::error_code remove_ec;
    if (!std::filesystem::remove(f.path, remove_ec) || remove_ec) {
      pass.errors.push_back("cannot delete \"" + f.path.string() + "\": " + remove_ec.message());
      continue;
    }
    total -= f.bytes;
    pass.deleted.push_back(f.path.string());
    spdlog::warn("recording: deleted the session file {} ({} bytes; retention, recording.max_total_gb)",
                 f.path.string(), f.bytes);
  }
  for (const std::string& error : pass.errors) spdlog::error("recording: retention: {}", error);
  return pass;
}

}  // namespace respgate
