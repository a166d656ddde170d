#include "core/filters/temporal_variance.hpp"

#include <algorithm>

namespace respgate {

TemporalVarianceFilter::TemporalVarianceFilter(const TemporalVarianceParams& params, int width, int height)
    : p_(params),
      width_(width),
      height_(height),
      n_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
  p_.frames = std::clamp(p_.frames, 2, TemporalVarianceParams::kMaxFrames);
  p_.min_samples = std::clamp(p_.min_samples, 2, p_.frames);
  ring_.resize(static_cast<std::size_t>(p_.frames) * n_);
  sum_.resize(n_);
  sum2_.resize(n_);
  count_.resize(n_);
}

void TemporalVarianceFilter::reset() {
  std::fill(ring_.begin(), ring_.end(), std::uint16_t{0});
  std::fill(sum_.begin(), sum_.end(), 0U);
  std::fill(sum2_.begin(), sum2_.end(), std::uint64_t{0});
  std::fill(count_.begin(), count_.end(), std::uint8_t{0});
  head_ = 0;
}

bool TemporalVarianceFilter::apply(Frame& frame) {
  if (frame.width != width_ || frame.height != height_ || frame.depth.size() != n_ || frame.amplitude.size() != n_)
    return false;
  const double unit = static_cast<double>(frame.depth_unit_mm);
  // Compare count * (count * sum2 - sum^2) = count^2 (count - 1) * var ... in LSB^2, as doubles
  // from exact integers. kRelative: var * a^2 > relative * (sigma_ref * a_ref / unit)^2.
  const double k_sigma = p_.noise.sigma_mm_at_ref * p_.noise.ref_amplitude / unit;
  const double rel_k = p_.relative_threshold * k_sigma * k_sigma;
  const double abs_lsb2 = p_.absolute_threshold_mm2 / (unit * unit);
  const bool relative = p_.mode == VarianceThreshold::kRelative;
  const auto min_samples = static_cast<std::uint32_t>(p_.min_samples);
  std::uint16_t* plane = ring_.data() + static_cast<std::size_t>(head_) * n_;
  std::uint16_t* depth = frame.depth.data();
  const std::uint16_t* amp = frame.amplitude.data();
  // Raw pointers: the count is stored as u8, which may alias anything, so through the
  // vectors every iteration would reload their data pointers.
  std::uint32_t* const sum = sum_.data();
  std::uint64_t* const sum2 = sum2_.data();
  std::uint8_t* const count = count_.data();
  const std::size_t n = n_;
  std::size_t removed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t old = plane[i];
    std::uint32_t s = sum[i];
    std::uint64_t s2 = sum2[i];
    std::uint32_t c = count[i];
    if (old != 0) s -= old, s2 -= static_cast<std::uint64_t>(old) * old, --c;
    const std::uint32_t d = depth[i];
    plane[i] = static_cast<std::uint16_t>(d);
    if (d != 0) {
      s += d, s2 += static_cast<std::uint64_t>(d) * d, ++c;
      if (c >= min_samples) {
        // Unbiased variance (LSB^2) = (c * s2 - s^2) / (c (c - 1)); the numerator is exact.
        const auto num = static_cast<double>(static_cast<std::uint64_t>(c) * s2 - static_cast<std::uint64_t>(s) * s);
        const double var = num / static_cast<double>(c * (c - 1));
        const double a = std::max(static_cast<double>(amp[i]), 1.0);
        if (relative ? var * a * a > rel_k : var > abs_lsb2) {
          depth[i] = 0;
          ++removed;
        }
      }
    }
    sum[i] = s;
    sum2[i] = s2;
    count[i] = static_cast<std::uint8_t>(c);
  }
  head_ = head_ + 1 == p_.frames ? 0 : head_ + 1;
  last_removed_ = removed;
  return true;
}

}  // namespace respgate
