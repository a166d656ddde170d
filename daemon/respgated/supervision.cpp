#include "daemon/respgated/supervision.hpp"

#include <algorithm>

namespace respgate {

WatchTimeouts watch_timeouts(std::int64_t frame_period_ns) {
  WatchTimeouts t;
  t.acquisition_ns = std::max<std::int64_t>(10 * frame_period_ns, 500'000'000);
  t.processing_ns = t.acquisition_ns;
  return t;
}

void ThreadSupervisor::watch(WatchedThread t, const Heartbeat& beat, std::int64_t timeout_ns) {
  entries_[static_cast<std::size_t>(t)] = {&beat, timeout_ns};
}

LateMask ThreadSupervisor::late(std::int64_t now_ns, LateMask except) const {
  LateMask mask = 0;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    const LateMask bit = 1u << i;
    if (e.beat == nullptr || (except & bit) != 0) continue;
    if (now_ns - e.beat->last_ns.load(std::memory_order_relaxed) > e.timeout_ns) mask |= bit;
  }
  return mask;
}

std::int64_t ThreadSupervisor::timeout_ns(WatchedThread t) const {
  return entries_[static_cast<std::size_t>(t)].timeout_ns;
}
bool ThreadSupervisor::watched(WatchedThread t) const { return entries_[static_cast<std::size_t>(t)].beat != nullptr; }

const char* ThreadSupervisor::name(WatchedThread t) {
  static constexpr const char* kNames[kWatchedThreadCount] = {"acquisition", "processing", "publisher",
                                                              "commands",    "recorder",   "couch re-check"};
  return kNames[static_cast<std::size_t>(t)];
}

std::string ThreadSupervisor::describe(LateMask mask) {
  std::string text;
  for (unsigned i = 0; i < kWatchedThreadCount; ++i)
    if (mask & (1u << i)) text += (text.empty() ? "" : ", ") + std::string(name(static_cast<WatchedThread>(i)));
  return text.empty() ? "none" : text;
}

}  // namespace respgate
