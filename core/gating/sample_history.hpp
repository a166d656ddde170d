#pragma once
// The most recent samples of one surrogate signal, newest first: a fixed ring, allocation-free.
// The cycle detector times its cycles on it and the periodicity filter compares a sample with
// the same phase of the previous cycle on it.
#include <array>
#include <cstddef>
#include <cstdint>

namespace respgate {

struct TimedSample {
  std::int64_t t_ns = 0;
  double value = 0.0;
};

class SampleHistory {
 public:
  // 40 s at 50 Hz, 20 s at 100 Hz: longer than the slowest breathing cycle the gate accepts at
  // the frame rates it runs at.
  static constexpr std::size_t kCapacity = 2048;

  void push(std::int64_t t_ns, double value) { ring_[count_++ % kCapacity] = {t_ns, value}; }
  void clear() { count_ = 0; }
  [[nodiscard]] std::size_t size() const { return count_ < kCapacity ? count_ : kCapacity; }
  // ago = 0 is the newest sample; ago < size().
  [[nodiscard]] const TimedSample& newest(std::size_t ago) const { return ring_[(count_ - 1 - ago) % kCapacity]; }

 private:
  std::array<TimedSample, kCapacity> ring_{};
  std::size_t count_ = 0;
};

}  // namespace respgate
