#pragma once
// Bounded lock-free single-producer single-consumer ring.
//
// Capacity is a power of two; the head (written by the consumer) and the tail (written by
// the producer) live on separate cache lines, and each side caches the other's index so
// that the common case touches only its own line. Elements are constructed up front: push
// copies into a slot, pop copies out, so the steady state never allocates.
#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace respgate {

// g++ 12 warns on std::hardware_destructive_interference_size in headers; 64 is right on x86.
inline constexpr std::size_t kCacheLine = 64;

template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");
  static_assert(std::is_copy_assignable_v<T>);

 public:
  static constexpr std::size_t capacity() { return Capacity; }

  // Producer side. Returns false (and leaves the ring unchanged) when it is full.
  bool try_push(const T& value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ == Capacity) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ == Capacity) return false;
    }
    slots_[tail & kMask] = value;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer side. Returns false when empty.
  bool try_pop(T& out) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return false;
    }
    out = slots_[head & kMask];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Approximate fill level; exact only when called from one of the two sides while the
  // other is idle. For status reports.
  [[nodiscard]] std::size_t size_approx() const {
    return tail_.load(std::memory_order_acquire) - head_.load(std::memory_order_acquire);
  }

 private:
  static constexpr std::size_t kMask = Capacity - 1;

  alignas(kCacheLine) std::atomic<std::size_t> head_{0};  // consumer writes
  std::size_t tail_cache_ = 0;                            // consumer's copy of tail_
  alignas(kCacheLine) std::atomic<std::size_t> tail_{0};  // producer writes
  std::size_t head_cache_ = 0;                            // producer's copy of head_
  alignas(kCacheLine) std::array<T, Capacity> slots_{};
};

}  // namespace respgate
