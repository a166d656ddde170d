#include "drivers/wakeup.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <climits>
#include <ctime>

namespace respgate {

namespace {

// The futex word is the counter itself; std::atomic<std::uint32_t> is a plain 32-bit word.
auto* futex_word(std::atomic<std::uint32_t>& a) { return reinterpret_cast<std::uint32_t*>(&a); }

}  // namespace

void Wakeup::notify() {
  // seq_cst on both sides: either the waiter sees the new epoch before it sleeps, or this
  // side sees the waiter and wakes it.
  epoch_.fetch_add(1, std::memory_order_seq_cst);
  if (waiters_.load(std::memory_order_seq_cst) != 0)
    syscall(SYS_futex, futex_word(epoch_), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
}

void Wakeup::wait_for(std::uint32_t seen, std::int64_t timeout_ns) {
  if (timeout_ns <= 0) return;
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  if (epoch_.load(std::memory_order_seq_cst) == seen) {
    // Relative timeout on CLOCK_MONOTONIC; EAGAIN (the epoch moved) and EINTR just return.
    const timespec timeout{static_cast<time_t>(timeout_ns / 1'000'000'000),
                           static_cast<long>(timeout_ns % 1'000'000'000)};
    syscall(SYS_futex, futex_word(epoch_), FUTEX_WAIT_PRIVATE, seen, &timeout, nullptr, 0);
  }
  waiters_.fetch_sub(1, std::memory_order_seq_cst);
}

}  // namespace respgate
