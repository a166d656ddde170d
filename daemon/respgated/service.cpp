#include "daemon/respgated/service.hpp"

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include "drivers/clock.hpp"

namespace respgate {

namespace {

constexpr std::int64_t kPoll_ns = 50'000'000;  // how often the main thread looks at the loops

// What is logged once in a run, and the watchdog's state.
class ServiceWatch {
 public:
  ServiceWatch(GatingDaemon& daemon, const ServiceOptions& options)
      : daemon_(daemon), options_(options), start_ns_(monotonic_ns()) {
    std::uint64_t usec = 0;
    watchdog_ = sd_watchdog_enabled(0, &usec) > 0;
    ping_interval_ns_ = static_cast<std::int64_t>(usec) * 500;  // half the watchdog timeout
  }

  [[nodiscard]] std::int64_t start_ns() const { return start_ns_; }

  void update(std::int64_t now_ns) {
    report_ready();
    report_scheduling(now_ns);
    report_geometry();
    feed_watchdog(now_ns);
  }

 private:
  void report_ready() {
    if (ready_ || !daemon_.health().first_decision.load()) return;
    ready_ = true;
    sd_notify(0, "READY=1\nSTATUS=gating");
    spdlog::info("ready: decisions published");
  }

  void report_scheduling(std::int64_t now_ns) {
    if (rt_reported_ || now_ns - start_ns_ <= 500'000'000) return;
    rt_reported_ = true;
    const SharedState& s = daemon_.state();
    if (options_.realtime && !(s.realtime_acquisition.load() && s.realtime_processing.load()))
      spdlog::warn("SCHED_FIFO refused (no privilege or RT group scheduling); running with normal scheduling");
  }

  void report_geometry() {
    const SharedState& s = daemon_.state();
    if (geometry_reported_ || s.frames_processed.load() == 0 || s.decisions_published.load() == 0 ||
        (s.last_hold_reasons.load() & (kHoldNoCouch | kHoldNoPatient)) != 0)
      return;
    geometry_reported_ = true;
    spdlog::info("couch and patient found; regions frozen");
  }

  // The publisher reports the other loops' missed beats; its own is reported here.
  void report_publisher(LateMask late) {
    const bool p = (late & late_bit(WatchedThread::kPublisher)) != 0;
    if (p == publisher_late_) return;
    if (p)
      spdlog::error("watchdog: the publisher thread missed its heartbeat ({} ms); the systemd watchdog is not fed",
                    daemon_.supervisor().timeout_ns(WatchedThread::kPublisher) / 1'000'000);
    else
      spdlog::warn("watchdog: the publisher thread beats again");
    publisher_late_ = p;
  }

  [[nodiscard]] bool camera_given_up(std::int64_t now_ns) {
    const SharedState& s = daemon_.state();
    const bool given_up = options_.lost_restart_ns > 0 && s.source_lost.load() &&
                          now_ns - s.last_frame_ns.load() > options_.lost_restart_ns;
    if (given_up && !lost_restart_reported_)
      spdlog::critical("camera: no frame for {} s (daemon.source_lost_restart_s){}",
                       options_.lost_restart_ns / 1'000'000'000,
                       watchdog_ ? "; the systemd watchdog is no longer fed: systemd restarts respgated (last resort)"
                                 : "; not under a systemd watchdog: reopening goes on");
    lost_restart_reported_ = given_up;
    return given_up;
  }

  void feed_watchdog(std::int64_t now_ns) {
    const LateMask late = daemon_.supervisor().late(now_ns);
    report_publisher(late);
    const bool decisions_fresh =
        now_ns - daemon_.state().last_decision_published_ns.load() < 3 * daemon_.frame_period_ns();
    const bool given_up = camera_given_up(now_ns);
    if (watchdog_ && late == 0 && decisions_fresh && !given_up && now_ns - last_ping_ns_ >= ping_interval_ns_) {
      sd_notify(0, "WATCHDOG=1");
      last_ping_ns_ = now_ns;
    }
  }

  GatingDaemon& daemon_;
  const ServiceOptions& options_;
  const std::int64_t start_ns_;
  bool watchdog_ = false;
  std::int64_t ping_interval_ns_ = 0, last_ping_ns_ = 0;
  bool ready_ = false, rt_reported_ = false, geometry_reported_ = false;
  bool lost_restart_reported_ = false, publisher_late_ = false;
};

}  // namespace

StopCause serve(GatingDaemon& daemon, const sigset_t& signals, const ServiceOptions& options) {
  ServiceWatch watch(daemon, options);
  while (true) {
    const timespec wait{0, kPoll_ns};
    const int sig = sigtimedwait(&signals, nullptr, &wait);
    if (sig == SIGINT || sig == SIGTERM) {
      spdlog::info("signal {}: stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");
      return StopCause::kSignal;
    }
    const std::int64_t now = monotonic_ns();
    if (options.duration_s > 0 && static_cast<double>(now - watch.start_ns()) * 1e-9 >= options.duration_s) {
      spdlog::info("duration of {} s reached: stopping", options.duration_s);
      return StopCause::kDuration;
    }
    if (daemon.state().source_ended.load()) {
      spdlog::info("frame source ended: stopping");
      return StopCause::kSourceEnded;
    }
    if (daemon.state().loop_failed.load(std::memory_order_acquire)) return StopCause::kLoopFailed;
    watch.update(now);
  }
}

}  // namespace respgate
