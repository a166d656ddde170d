#pragma once
// The median of the values a fixed ring has been given (count of them so far; the ring keeps
// the last N): 0 before the first. Allocation-free.
#include <algorithm>
#include <array>
#include <cstddef>

namespace respgate {

template <std::size_t N>
double recent_median(const std::array<double, N>& ring, std::size_t count) {
  const std::size_t n = std::min(count, N);
  if (n == 0) return 0.0;
  std::array<double, N> sorted = ring;
  std::sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n));
  return n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
}

}  // namespace respgate
