#pragma once
// Helpers for the recording and replay tests: make a phantom session file, run respgatectl
// replay, and read back what a session file or a replay CSV holds.
#include <dirent.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/recording/recording_reader.hpp"
#include "daemon_process.hpp"

namespace respgate::test {

inline std::string sim_session_path() { return binary_dir() + "/tests/tools/respgate-sim-session"; }

// Runs a command line through the shell; returns its exit status.
inline int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline bool make_sim_session(const std::string& path, double seconds, int width, int height,
                             const std::string& extra = "") {
  return run(sim_session_path() + " --out " + path + " --seconds " + std::to_string(seconds) + " --width " +
             std::to_string(width) + " --height " + std::to_string(height) + " " + extra + " 2>/dev/null") == 0;
}

// The files in a directory whose names end in suffix.
inline std::vector<std::string> files_in(const std::string& dir, const std::string& suffix) {
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
        out.push_back(dir + "/" + name);
    }
    closedir(d);
  }
  return out;
}

inline std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What the tests look at in a SIGNALS record (daemon/respgated/signals_record.hpp).
struct SignalRecord {
  std::uint64_t seq = 0;
  bool has_frame = false;
  bool beam_enable = false;
  std::uint32_t hold_reasons = 0;
  double gating_signal = 0.0;     // NaN for null
  std::string gate_mode;          // "" in files written before it
  std::string breath_hold_state;  // breath-hold mode only
  double hold_time_s = 0.0, hold_time_left_s = 0.0;
  std::uint32_t breath_holds = 0;
  double window_lower = 0.0, window_upper = 0.0;
};
// An EVENT record: its kind and its numeric fields (session_end's counters).
struct EventRecord {
  std::string kind;
  std::string json;  // the whole record
  std::map<std::string, std::uint64_t> counters;
  [[nodiscard]] std::uint64_t counter(const std::string& name) const {
    const auto it = counters.find(name);
    return it == counters.end() ? UINT64_MAX : it->second;
  }
};

struct SessionContents {
  bool opened = false;
  std::string error;
  recording::SessionHeader header;
  std::vector<SignalRecord> signals;  // in file order
  std::vector<EventRecord> events;
  std::size_t frames = 0, truths = 0;
  std::vector<recording::ReadIssue> issues;
};

// (session_files.cpp: the only test source that compiles the JSON library)
SignalRecord parse_signal_record(std::string_view json);
EventRecord parse_event_record(std::string_view json);
SessionContents read_session(const std::string& path);

// A replay CSV: its header names and rows of cells (as text).
struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] int column(const std::string& name) const {
    for (std::size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == name) return static_cast<int>(i);
    return -1;
  }
};

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

inline Csv read_csv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  if (std::getline(in, line)) csv.columns = split_csv_line(line);
  while (std::getline(in, line)) csv.rows.push_back(split_csv_line(line));
  return csv;
}

}  // namespace respgate::test
