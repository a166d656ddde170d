#include "core/filters/temporal_average.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace respgate {

TemporalAverageFilter::TemporalAverageFilter(const TemporalAverageParams& params, int width, int height)
    : p_(params),
      width_(width),
      height_(height),
      n_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
  p_.frames = std::clamp(p_.frames, 1, TemporalAverageParams::kMaxFrames);
  ring_.resize(static_cast<std::size_t>(p_.frames) * n_);
  sum_.resize(n_);
  count_.resize(n_);
}

void TemporalAverageFilter::reset() {
  std::fill(ring_.begin(), ring_.end(), std::uint16_t{0});
  std::fill(sum_.begin(), sum_.end(), 0U);
  std::fill(count_.begin(), count_.end(), std::uint8_t{0});
  head_ = 0;
}

bool TemporalAverageFilter::apply(Frame& frame) {
  if (frame.width != width_ || frame.height != height_ || frame.depth.size() != n_) return false;
  const double reset_lsb = p_.reset_mm / static_cast<double>(frame.depth_unit_mm);
  const std::int64_t reset = p_.reset_mm <= 0.0 ? -1 : static_cast<std::int64_t>(std::min(reset_lsb, 1e9));
  const std::size_t frames = static_cast<std::size_t>(p_.frames);
  std::uint16_t* plane = ring_.data() + static_cast<std::size_t>(head_) * n_;
  std::uint16_t* depth = frame.depth.data();
  // Raw pointers: the count is stored as u8, which may alias anything, so through the
  // vectors every iteration would reload their data pointers.
  std::uint16_t* const ring = ring_.data();
  std::uint32_t* const sum = sum_.data();
  std::uint8_t* const count = count_.data();
  const std::size_t n = n_;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t old = plane[i];
    std::uint32_t s = sum[i];
    std::uint32_t c = count[i];
    if (old != 0) s -= old, --c;
    const std::uint32_t d = depth[i];
    // |d - s / c| > reset  <=>  |d c - s| > reset c
    if (d != 0 && c != 0 && reset >= 0 &&
        std::llabs(static_cast<std::int64_t>(d) * c - static_cast<std::int64_t>(s)) >
            reset * static_cast<std::int64_t>(c)) {
      for (std::size_t k = 0; k < frames; ++k) ring[k * n + i] = 0;
      s = 0;
      c = 0;
    }
    plane[i] = static_cast<std::uint16_t>(d);
    if (d != 0) {
      s += d;
      ++c;
      depth[i] = static_cast<std::uint16_t>((s + c / 2) / c);
    }
    sum[i] = s;
    count[i] = static_cast<std::uint8_t>(c);
  }
  head_ = head_ + 1 == p_.frames ? 0 : head_ + 1;
  return true;
}

}  // namespace respgate
