#pragma once
// Raw correlation samples of a four-phase (4-tap) continuous-wave ToF camera, as the sensor
// delivers them before any decoding: per pixel four u16 samples c0..c3 taken at 0, 90, 180 and
// 270 degrees of the modulation. core/tof/tof_decode.hpp turns them into a Frame (distance,
// amplitude). Sized once with resize(); later resizes to the same size do not allocate.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace respgate {

struct RawPhaseFrame {
  std::uint64_t seq = 0;        // source sequence number
  std::int64_t capture_ns = 0;  // CLOCK_MONOTONIC at exposure
  int width = 0;
  int height = 0;
  double modulation_hz = 20e6;  // continuous-wave modulation frequency
  // samples[k][i]: correlation sample at k * 90 degrees of pixel i (row-major, index(u, v)).
  std::array<std::vector<std::uint16_t>, 4> samples;

  void resize(int w, int h) {
    width = w;
    height = h;
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    for (auto& plane : samples) plane.resize(n);
  }
  [[nodiscard]] std::size_t pixel_count() const { return samples[0].size(); }
  [[nodiscard]] std::size_t index(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
  }
};

}  // namespace respgate
