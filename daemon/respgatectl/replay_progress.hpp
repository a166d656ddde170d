#pragma once
// respgatectl replay's progress line on a terminal: percent, frames, elapsed time and ETA,
// redrawn in place at most every 250 ms on stderr. Nothing at all when stderr is not a
// terminal, so that scripts, logs and CSV output stay clean.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace respgate::ctl {

// The line for a share done (0..1) after elapsed_s with frames replayed (pure: tested).
std::string progress_line(double done_share, std::uint64_t frames, double elapsed_s);

class ReplayProgress {
 public:
  // out: where the line goes; enabled: draw at all (isatty of out's descriptor).
  ReplayProgress(std::FILE* out, bool enabled);
  ~ReplayProgress();
  ReplayProgress(const ReplayProgress&) = delete;
  ReplayProgress& operator=(const ReplayProgress&) = delete;

  // done_share: how much of the replay is done, 0..1. Cheap when not due: one clock read.
  void update(double done_share, std::uint64_t frames);
  // Clears the line (before the summary is printed).
  void finish();

 private:
  std::FILE* out_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace respgate::ctl
