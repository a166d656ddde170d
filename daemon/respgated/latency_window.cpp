#include "daemon/respgated/latency_window.hpp"

#include <algorithm>

namespace respgate {

LatencyWindow::LatencyWindow(std::int64_t window_ns, std::size_t capacity)
    : window_ns_(window_ns), entries_(std::max<std::size_t>(capacity, 1)) {
  scratch_.reserve(entries_.size());
}

void LatencyWindow::add(std::int64_t at_ns, std::int64_t latency_ns) {
  entries_[next_] = {at_ns, latency_ns};
  next_ = (next_ + 1) % entries_.size();
  size_ = std::min(size_ + 1, entries_.size());
}

std::int64_t LatencyWindow::p99_ns(std::int64_t now_ns) {
  scratch_.clear();
  for (std::size_t i = 0; i < size_; ++i)
    if (const Entry& e = entries_[i]; now_ns - e.at_ns <= window_ns_) scratch_.push_back(e.latency_ns);
  if (scratch_.empty()) return 0;
  // Nearest rank: the smallest value with at least 99 % of the entries at or below it.
  const std::size_t rank = (scratch_.size() * 99 + 99) / 100;
  const auto nth = scratch_.begin() + static_cast<std::ptrdiff_t>(rank - 1);
  std::nth_element(scratch_.begin(), nth, scratch_.end());
  return *nth;
}

}  // namespace respgate
