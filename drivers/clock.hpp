#pragma once
// The operating system's clocks, for the edges (sources, loops, programs): monotonic
// nanoseconds inside a process, the wall clock only where a timestamp leaves it (DDS samples
// carry both). core/ takes its times as arguments and reads no clock.
#include <cerrno>
#include <cstdint>
#include <ctime>

namespace respgate {

inline std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
inline std::int64_t monotonic_ns() { return clock_ns(CLOCK_MONOTONIC); }
inline std::int64_t utc_ns() { return clock_ns(CLOCK_REALTIME); }

// Sleeps until the monotonic clock reaches deadline_ns (at once if it has), through signals.
inline void sleep_until_ns(std::int64_t deadline_ns) {
  const timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000), static_cast<long>(deadline_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

inline void sleep_for_ns(std::int64_t ns) {
  timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, nullptr);
}

}  // namespace respgate
