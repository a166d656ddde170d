#pragma once
// A depth frame as the camera delivers it: radial distance and amplitude per pixel.
#include <array>
#include <cstdint>
#include <vector>

namespace respgate {

// Ground truth a simulated source attaches to a frame (names come from the source).
inline constexpr int kMaxTruthChannels = 16;

struct Frame {
  std::uint64_t seq = 0;        // source sequence number; gaps mean lost frames
  std::int64_t capture_ns = 0;  // CLOCK_MONOTONIC at exposure
  int width = 0;
  int height = 0;
  float depth_unit_mm = 0.25f;           // value of one depth LSB
  std::vector<std::uint16_t> depth;      // radial distance along the pixel's ray; 0 = invalid
  std::vector<std::uint16_t> amplitude;  // modulation amplitude (arbitrary units)
  std::array<float, kMaxTruthChannels> truth{};
  int truth_count = 0;

  // Sizes the buffers once; calling it again with the same size does not allocate. A negative
  // size gives no pixels (the product of two negative ints must not become a huge buffer; GCC 12
  // at -O3 also warns about that path, -Wstringop-overflow, where it is inlined).
  void resize(int w, int h) {
    width = w;
    height = h;
    depth.resize(w > 0 && h > 0 ? static_cast<std::size_t>(w) * static_cast<std::size_t>(h) : 0);
    amplitude.resize(depth.size());
  }
  [[nodiscard]] std::size_t pixel_count() const { return depth.size(); }
  [[nodiscard]] std::size_t index(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
  }
};

}  // namespace respgate
