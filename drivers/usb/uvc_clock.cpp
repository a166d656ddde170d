#include "drivers/usb/uvc_clock.hpp"

#include <cmath>
#include <stdexcept>

namespace respgate::uvc {
namespace {

// The unwrapped value of a 32-bit tick count nearest to a reference.
std::int64_t unwrap_near(std::uint32_t ticks, std::int64_t reference) {
  const auto delta = static_cast<std::int32_t>(ticks - static_cast<std::uint32_t>(reference));
  return reference + delta;
}

}  // namespace

UvcDeviceClock::UvcDeviceClock(std::uint32_t clock_frequency_hz)
    : nominal_ns_per_tick_(clock_frequency_hz > 0 ? 1e9 / clock_frequency_hz : 0.0) {
  if (clock_frequency_hz == 0) throw std::invalid_argument("UvcDeviceClock: dwClockFrequency is 0");
  slope_ns_per_tick_ = nominal_ns_per_tick_;
}

void UvcDeviceClock::clear() noexcept {
  next_ = 0;
  count_ = 0;
}

void UvcDeviceClock::add_sample(std::uint32_t source_time_clock_ticks, std::int64_t host_receive_ns) noexcept {
  std::int64_t device_ticks = source_time_clock_ticks;
  if (count_ > 0) {
    device_ticks = unwrap_near(source_time_clock_ticks, newest_device_ticks_);
    if (device_ticks < newest_device_ticks_) {
      ++restarts_;
      clear();
      device_ticks = source_time_clock_ticks;
    }
  }
  window_[next_] = {device_ticks, host_receive_ns};
  next_ = (next_ + 1) % kWindowSamples;
  if (count_ < kWindowSamples) ++count_;
  newest_device_ticks_ = device_ticks;
  newest_host_ns_ = host_receive_ns;
  refit();
}

void UvcDeviceClock::refit() noexcept {
  // Centred sums relative to the newest sample keep the doubles far from their precision limit.
  double mean_x = 0;
  double mean_y = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    mean_x += static_cast<double>(window_[i].device_ticks - newest_device_ticks_);
    mean_y += static_cast<double>(window_[i].host_ns - newest_host_ns_);
  }
  mean_x /= static_cast<double>(count_);
  mean_y /= static_cast<double>(count_);
  double sxx = 0;
  double sxy = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    const double dx = static_cast<double>(window_[i].device_ticks - newest_device_ticks_) - mean_x;
    const double dy = static_cast<double>(window_[i].host_ns - newest_host_ns_) - mean_y;
    sxx += dx * dx;
    sxy += dx * dy;
  }
  // Until the samples span some device time, the nominal frequency is the better slope.
  slope_ns_per_tick_ = (count_ >= kMinSamples && sxx > 0) ? sxy / sxx : nominal_ns_per_tick_;
  offset_ns_ = mean_y - slope_ns_per_tick_ * mean_x;
  drift_ppm_ = (nominal_ns_per_tick_ / slope_ns_per_tick_ - 1.0) * 1e6;
  double squares = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    const double x = static_cast<double>(window_[i].device_ticks - newest_device_ticks_);
    const double y = static_cast<double>(window_[i].host_ns - newest_host_ns_);
    const double r = y - (offset_ns_ + slope_ns_per_tick_ * x);
    squares += r * r;
  }
  jitter_rms_ns_ = std::sqrt(squares / static_cast<double>(count_));
}

UvcHostTime UvcDeviceClock::to_host(std::uint32_t device_ticks) const noexcept {
  if (!ready()) return {};
  const std::int64_t dticks = unwrap_near(device_ticks, newest_device_ticks_) - newest_device_ticks_;
  const double host =
      static_cast<double>(newest_host_ns_) + offset_ns_ + slope_ns_per_tick_ * static_cast<double>(dticks);
  return {true, std::llround(host)};
}

}  // namespace respgate::uvc
