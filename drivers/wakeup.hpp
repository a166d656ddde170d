#pragma once
// Wakes a consumer thread when its producer hands something over (a frame, a result, a
// command, a free slot), so that no loop sleeps to poll a ring. A futex on a counter: the
// producer bumps it and wakes the sleeper only if one waits (no system call otherwise);
// the consumer sleeps until the counter moves or a timeout passes. The timeout is always
// bounded, so that a loop still beats its heartbeat and decides its timeouts (frame timeout
// holds, supervision) when nothing arrives. Neither side allocates, locks or logs.
//
// Use: seen = epoch(); check the rings; if there is nothing to do, wait_for(seen, timeout).
// A hand-over after epoch() returns the wait at once, so no wake-up is lost.
#include <atomic>
#include <cstdint>

namespace respgate {

class Wakeup {
 public:
  [[nodiscard]] std::uint32_t epoch() const { return epoch_.load(std::memory_order_seq_cst); }
  // Producer side, after the hand-over (the ring push).
  void notify();
  // Consumer side: returns when the epoch differs from seen, after timeout_ns at the latest
  // (or spuriously: the caller re-checks its rings either way).
  void wait_for(std::uint32_t seen, std::int64_t timeout_ns);

 private:
  std::atomic<std::uint32_t> epoch_{0};
  std::atomic<std::uint32_t> waiters_{0};
};

}  // namespace respgate
