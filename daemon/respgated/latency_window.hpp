#pragma once
// The capture-to-publish latency of the decisions of the last minute (or any window), and its
// 99th percentile for DaemonStatus. Fixed memory, allocated at construction: adding an entry
// never allocates; the oldest entry gives way when the window holds more than capacity.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace respgate {

class LatencyWindow {
 public:
  LatencyWindow(std::int64_t window_ns, std::size_t capacity);

  void add(std::int64_t at_ns, std::int64_t latency_ns);
  // The 99th percentile (nearest rank) of the entries added after now_ns - window; 0 if none.
  [[nodiscard]] std::int64_t p99_ns(std::int64_t now_ns);

 private:
  struct Entry {
    std::int64_t at_ns = 0;
    std::int64_t latency_ns = 0;
  };
  std::int64_t window_ns_;
  std::vector<Entry> entries_;  // a ring: next_ is the oldest once it is full
  std::size_t next_ = 0, size_ = 0;
  std::vector<std::int64_t> scratch_;
};

}  // namespace respgate
