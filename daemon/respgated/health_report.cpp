#include "daemon/respgated/health_report.hpp"

#include <spdlog/spdlog.h>

namespace respgate {

void HealthReport::update(std::int64_t now_ns, LateMask late, bool duplicate, const std::string& other_participant) {
  report_threads(late);
  report_source(now_ns);
  report_duplicate(duplicate, other_participant);
}

void HealthReport::report_threads(LateMask late) {
  if (late == late_) return;
  const LateMask started = late & ~late_, ended = late_ & ~late;
  for (unsigned i = 0; i < kWatchedThreadCount; ++i) {
    const auto t = static_cast<WatchedThread>(i);
    if (started & late_bit(t))
      spdlog::error(
          "watchdog: the {} thread missed its heartbeat ({} ms); holding the beam (watchdog), "
          "the systemd watchdog is not fed",
          ThreadSupervisor::name(t), supervisor_ ? supervisor_->timeout_ns(t) / 1'000'000 : 0);
    if (ended & late_bit(t)) spdlog::warn("watchdog: the {} thread beats again", ThreadSupervisor::name(t));
  }
  late_ = late;
}

void HealthReport::report_source(std::int64_t now_ns) {
  const bool lost = state_.source_lost.load(std::memory_order_relaxed);
  const std::uint64_t reopens = state_.source_reopens.load(std::memory_order_relaxed);
  if (lost && !lost_) {
    lost_since_ns_ = state_.last_frame_ns.load(std::memory_order_relaxed);
    reopens_at_loss_ = reopens;
    next_reminder_ns_ = now_ns + kLostReminder_ns;
    spdlog::error("camera: no frame for {} ms ({}); holding the beam (camera_fault), reopening the source",
                  (now_ns - lost_since_ns_) / 1'000'000,
                  state_.source_lost_by_fault.load(std::memory_order_relaxed) ? "reads fail" : "reads time out");
  } else if (lost && now_ns >= next_reminder_ns_) {
    next_reminder_ns_ += kLostReminder_ns;
    spdlog::error("camera: still no frame after {} s; {} reopen attempts failed, still trying",
                  (now_ns - lost_since_ns_) / 1'000'000'000,
                  state_.source_reopen_failures.load(std::memory_order_relaxed));
  } else if (!lost && lost_) {
    spdlog::warn("camera: frames again after {:.1f} s without ({} reopen attempts); camera_fault cleared",
                 static_cast<double>(state_.last_frame_ns.load(std::memory_order_relaxed) - lost_since_ns_) * 1e-9,
                 reopens - reopens_at_loss_);
  }
  lost_ = lost;
}

void HealthReport::report_duplicate(bool duplicate, const std::string& other_participant) {
  if (duplicate == duplicate_) return;
  if (duplicate)
    spdlog::error(
        "another respgated (DDS participant {}) publishes decisions for this room; holding the beam "
        "(duplicate_daemon) while its decisions keep coming. Stop one of the two.",
        other_participant.empty() ? "unknown" : other_participant);
  else
    spdlog::warn("no decision of the other respgated for this room any more; duplicate_daemon cleared");
  duplicate_ = duplicate;
}

}  // namespace respgate
