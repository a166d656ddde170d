#pragma once
// What the publisher thread tells the operator about the faults supervision finds: a log line
// when a fault starts and one when it ends (never one per frame; a reminder every minute while
// the camera stays lost), and whether DaemonStatus says "degraded".
#include <cstdint>
#include <string>

#include "daemon/respgated/shared_state.hpp"
#include "daemon/respgated/supervision.hpp"

namespace respgate {

class HealthReport {
 public:
  explicit HealthReport(const SharedState& state, const ThreadSupervisor* supervisor = nullptr)
      : state_(state), supervisor_(supervisor) {}

  // late: the threads late now; duplicate: another daemon's decisions for the room are seen.
  void update(std::int64_t now_ns, LateMask late, bool duplicate, const std::string& other_participant);
  // A thread is late, the camera is lost or another daemon decides for this room.
  [[nodiscard]] bool degraded() const { return late_ != 0 || lost_ || duplicate_; }

 private:
  void report_threads(LateMask late);
  void report_source(std::int64_t now_ns);
  void report_duplicate(bool duplicate, const std::string& other_participant);

  static constexpr std::int64_t kLostReminder_ns = 60'000'000'000;
  const SharedState& state_;
  const ThreadSupervisor* supervisor_;
  LateMask late_ = 0;
  bool lost_ = false, duplicate_ = false;
  std::int64_t lost_since_ns_ = 0, next_reminder_ns_ = 0;
  std::uint64_t reopens_at_loss_ = 0;
};

}  // namespace respgate
