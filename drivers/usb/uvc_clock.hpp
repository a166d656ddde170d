#pragma once
// Maps the camera's clock onto the host's monotonic clock. A UVC camera stamps payloads with
// its own clock (dwClockFrequency ticks per second, from the VideoControl interface header):
// the PTS is when exposure of the frame began, the SCR's source time clock is when a payload
// was sent (UVC 1.5, 2.4.3.3). Each SCR, paired with the host time its payload arrived, is a
// sample; a least-squares line through the last kWindowSamples of them gives offset and drift,
// and a frame's capture time is its PTS through that line. The 32-bit device counter wraps
// (every 143 s at 30 MHz); samples are unwrapped, so they must come at least once per half
// wrap. Fixed arrays; no allocation, no exceptions.
#include <array>
#include <cstddef>
#include <cstdint>

namespace respgate::uvc {

struct UvcHostTime {
  bool valid = false;  // false until the fit has kMinSamples samples
  std::int64_t host_ns = 0;
};

class UvcDeviceClock {
 public:
  static constexpr std::size_t kWindowSamples = 256;
  static constexpr std::size_t kMinSamples = 8;

  explicit UvcDeviceClock(std::uint32_t clock_frequency_hz);

  // One (SCR source time clock, host receive time) pair. A device time that goes backwards is
  // a restarted camera: the window is emptied and begins again with this sample.
  void add_sample(std::uint32_t source_time_clock_ticks, std::int64_t host_receive_ns) noexcept;
  // A device time (a PTS) on the host clock. It is unwrapped as the 32-bit value nearest the
  // newest sample, so it must lie within half a wrap of it.
  [[nodiscard]] UvcHostTime to_host(std::uint32_t device_ticks) const noexcept;

  [[nodiscard]] bool ready() const { return count_ >= kMinSamples; }
  [[nodiscard]] std::size_t samples() const { return count_; }
  // How much faster the device clock runs than dwClockFrequency says, measured on the host's
  // clock, in parts per million (positive: the device counts more ticks per host second).
  [[nodiscard]] double device_drift_ppm() const { return drift_ppm_; }
  // The RMS distance of the samples from the line: transfer latency jitter plus clock noise.
  [[nodiscard]] double jitter_rms_ns() const { return jitter_rms_ns_; }
  [[nodiscard]] std::uint64_t restarts() const { return restarts_; }

 private:
  void refit() noexcept;
  void clear() noexcept;

  struct Sample {
    std::int64_t device_ticks;  // unwrapped
    std::int64_t host_ns;
  };
  double nominal_ns_per_tick_;
  std::array<Sample, kWindowSamples> window_{};
  std::size_t next_ = 0;  // where the next sample goes (a ring)
  std::size_t count_ = 0;
  std::int64_t newest_device_ticks_ = 0;
  std::int64_t newest_host_ns_ = 0;
  // The fitted line, relative to the newest sample: host = newest_host + offset + slope * dticks.
  double offset_ns_ = 0;
  double slope_ns_per_tick_ = 0;
  double drift_ppm_ = 0;
  double jitter_rms_ns_ = 0;
  std::uint64_t restarts_ = 0;
};

}  // namespace respgate::uvc
