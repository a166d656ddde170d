#include "replay_progress.hpp"

#include <algorithm>
#include <cmath>

namespace respgate::ctl {

namespace {

constexpr auto kRedrawPeriod = std::chrono::milliseconds(250);

std::string clock_text(double seconds) {
  const auto s = static_cast<long long>(std::max(0.0, std::round(seconds)));
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(text, sizeof text, "%lld:%02lld", s / 60, s % 60);
  return text;
}

}  // namespace

std::string progress_line(double done_share, std::uint64_t frames, double elapsed_s) {
  const double share = std::clamp(done_share, 0.0, 1.0);
  // No ETA before anything measurable is done.
  const std::string eta = share > 0.001 ? clock_text(elapsed_s * (1.0 - share) / share) : std::string("--:--");
  char text[128];
  std::snprintf(text, sizeof text, "replay %5.1f%%  %llu frames  elapsed %s  ETA %s", 100.0 * share,
                static_cast<unsigned long long>(frames), clock_text(elapsed_s).c_str(), eta.c_str());
  return text;
}

ReplayProgress::ReplayProgress(std::FILE* out, bool enabled)
    : out_(out), enabled_(enabled), start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

ReplayProgress::~ReplayProgress() { finish(); }

void ReplayProgress::update(double done_share, std::uint64_t frames) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < kRedrawPeriod) return;
  last_draw_ = now;
  const double elapsed_s = std::chrono::duration<double>(now - start_).count();
  // Carriage return, the line, then erase to the end of the line (a shorter line leaves nothing behind).
  std::fprintf(out_, "\r%s\033[K", progress_line(done_share, frames, elapsed_s).c_str());
  std::fflush(out_);
  drawn_ = true;
}

void ReplayProgress::finish() {
  if (!drawn_) return;
  std::fprintf(out_, "\r\033[K");
  std::fflush(out_);
  drawn_ = false;
}

}  // namespace respgate::ctl
