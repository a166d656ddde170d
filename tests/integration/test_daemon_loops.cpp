// The pieces the daemon's loops are made of: the wake-up between a producer and a consumer
// (no lost wake-up, a bounded wait), the loop thread (stopped by its token, an exception
// marks the daemon failed instead of terminating it) and the latency window of DaemonStatus.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "daemon/respgated/latency_window.hpp"
#include "daemon/respgated/loop_thread.hpp"
#include "drivers/clock.hpp"
#include "drivers/wakeup.hpp"

using namespace respgate;

TEST_CASE("a wait returns at once when the epoch moved after it was read") {
  Wakeup w;
  const std::uint32_t seen = w.epoch();
  w.notify();
  const std::int64_t t0 = monotonic_ns();
  w.wait_for(seen, 5'000'000'000);
  CHECK(monotonic_ns() - t0 < 1'000'000'000);
}

TEST_CASE("a wait without a notify ends after its timeout") {
  Wakeup w;
  const std::int64_t t0 = monotonic_ns();
  w.wait_for(w.epoch(), 20'000'000);
  const std::int64_t waited = monotonic_ns() - t0;
  CHECK(waited >= 19'000'000);
  CHECK(waited < 2'000'000'000);
}

TEST_CASE("a notify wakes a waiting consumer") {
  Wakeup w;
  std::atomic<bool> woke{false};
  std::int64_t waited_ns = 0;
  std::thread consumer([&] {
    const std::int64_t t0 = monotonic_ns();
    const std::uint32_t seen = w.epoch();
    while (!woke.load()) w.wait_for(seen, 10'000'000'000);
    waited_ns = monotonic_ns() - t0;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  woke = true;
  w.notify();
  consumer.join();
  CHECK(waited_ns < 5'000'000'000);
}

TEST_CASE("a loop thread stops by its token, and an exception marks the daemon failed") {
  std::atomic<bool> failed{false};
  std::atomic<int> turns{0};
  {
    LoopThread loop(
        "test",
        [&](std::stop_token stop) {
          while (!stop.stop_requested()) {
            ++turns;
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
          }
        },
        failed);
    loop.start();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    loop.stop();
  }
  CHECK(turns.load() > 0);
  CHECK_FALSE(failed.load());
  {
    LoopThread thrower(
        "thrower", [](std::stop_token) { throw std::runtime_error("no DDS"); }, failed);
    thrower.start();
  }  // the destructor joins
  CHECK(failed.load());
}

TEST_CASE("the latency window's p99 covers its window only") {
  LatencyWindow window(60'000'000'000, 1000);
  CHECK(window.p99_ns(0) == 0);
  for (int i = 1; i <= 100; ++i) window.add(1'000'000'000, i * 1000);
  CHECK(window.p99_ns(1'000'000'000) == 99'000);
  window.add(2'000'000'000, 5'000'000);
  CHECK(window.p99_ns(2'000'000'000) == 100'000);     // 101 entries: the 100th smallest
  CHECK(window.p99_ns(61'500'000'000) == 5'000'000);  // only the newest is within the minute
}

TEST_CASE("the latency window gives way to new entries when full") {
  LatencyWindow window(60'000'000'000, 10);
  for (int i = 0; i < 10; ++i) window.add(0, 1'000'000);
  for (int i = 0; i < 10; ++i) window.add(0, 1000);
  CHECK(window.p99_ns(0) == 1000);
}
