// Run under ThreadSanitizer by .ci/run (tsan preset) as well as in the normal build.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdlib>
#include <thread>

#include "core/rt/frame_pool.hpp"
#include "core/rt/spsc_ring.hpp"

using namespace respgate;

namespace {
std::uint64_t item_count() {
  const char* env = std::getenv("RESPGATE_RING_ITEMS");
  return env ? std::strtoull(env, nullptr, 10) : 3'000'000ull;
}
}  // namespace

TEST_CASE("ring: fills to capacity, refuses more, empties in order") {
  SpscRing<int, 8> ring;
  int x = 0;
  CHECK_FALSE(ring.try_pop(x));
  for (int i = 0; i < 8; ++i) REQUIRE(ring.try_push(i));
  CHECK_FALSE(ring.try_push(99));
  for (int i = 0; i < 8; ++i) {
    REQUIRE(ring.try_pop(x));
    CHECK(x == i);
  }
  CHECK_FALSE(ring.try_pop(x));
}

TEST_CASE("ring: concurrent producer and consumer lose, duplicate and reorder nothing") {
  const std::uint64_t n = item_count();
  SpscRing<std::uint64_t, 1024> ring;
  std::uint64_t received = 0, out_of_order = 0, full_events = 0;
  std::thread consumer([&] {
    std::uint64_t expected = 0, v = 0;
    while (expected < n) {
      if (!ring.try_pop(v)) continue;
      if (v != expected) ++out_of_order;
      expected = v + 1;
      ++received;
    }
  });
  for (std::uint64_t i = 0; i < n; ++i)
    while (!ring.try_push(i)) ++full_events;
  consumer.join();
  INFO("items " << n << ", producer found the ring full " << full_events << " times");
  CHECK(received == n);
  CHECK(out_of_order == 0);
}

TEST_CASE("frame pool: slots circulate between two threads, each owned by one side") {
  FramePool<4> pool(16, 8);
  constexpr std::uint64_t kFrames = 200'000;
  std::uint64_t checked = 0, bad = 0;
  std::thread processing([&] {
    FramePool<4>::Index i = 0;
    std::uint64_t expected = 1;
    while (expected <= kFrames) {
      if (!pool.take_filled(i)) continue;
      const Frame& f = pool.frame(i);
      if (f.seq != expected || f.depth[0] != static_cast<std::uint16_t>(expected)) ++bad;
      ++expected;
      ++checked;
      while (!pool.release(i)) {
      }
    }
  });
  for (std::uint64_t s = 1; s <= kFrames; ++s) {
    FramePool<4>::Index i = 0;
    while (!pool.acquire_free(i)) {
    }
    Frame& f = pool.frame(i);
    f.seq = s;
    f.depth[0] = static_cast<std::uint16_t>(s);
    while (!pool.publish_filled(i)) {
    }
  }
  processing.join();
  CHECK(checked == kFrames);
  CHECK(bad == 0);
}
