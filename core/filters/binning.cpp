#include "core/filters/binning.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace respgate {

int binning_factor(const BinningParams& params, int width, int height) {
  if (params.factor != BinningParams::kAuto) return params.factor;
  return static_cast<long>(width) * static_cast<long>(height) > kAutoBinningAbovePixels ? 2 : 1;
}

FrameBinner::FrameBinner(int factor, double edge_mm, const InvalidMaskParams& mask)
    : factor_(factor), edge_mm_(edge_mm), mask_(mask) {
  if (factor < 1 || factor > BinningParams::kMaxFactor)
    throw std::invalid_argument("binning: factor must be in [1, " + std::to_string(BinningParams::kMaxFactor) +
                                "], not " + std::to_string(factor));
}

namespace {
struct BlockSums {
  std::uint32_t depth_sum = 0, amplitude_sum = 0, all_amplitude_sum = 0;
  std::uint32_t depth_min = 65535, depth_max = 0;
  std::uint32_t valid = 0;
};

std::uint16_t rounded_mean(std::uint32_t sum, std::uint32_t count) {
  return static_cast<std::uint16_t>((sum + count / 2) / count);
}

// One camera pixel into its block's sums; returns 1 when the mask removed it. (A branchless
// form measured 60 % slower: the branches on invalid pixels predict well in a ToF image.)
template <bool kMasking>
std::uint32_t add_pixel(BlockSums& b, std::uint32_t d, std::uint16_t a, const InvalidMaskRule& rule) {
  b.all_amplitude_sum += a;
  if (d == 0) return 0;
  if (kMasking && !rule.keeps(d, a)) return 1;
  b.depth_sum += d;
  b.amplitude_sum += a;
  b.depth_min = std::min(b.depth_min, d);
  b.depth_max = std::max(b.depth_max, d);
  ++b.valid;
  return 0;
}

void write_block(const BlockSums& b, std::uint32_t block, std::uint32_t edge_lsb, std::uint16_t& depth,
                 std::uint16_t& amplitude) {
  const bool enough = 2 * b.valid >= block && b.depth_max - b.depth_min <= edge_lsb;
  depth = enough ? rounded_mean(b.depth_sum, b.valid) : 0;
  amplitude = b.valid > 0 ? rounded_mean(b.amplitude_sum, b.valid) : rounded_mean(b.all_amplitude_sum, block);
}

// Every block of factor x factor; the factor a compile-time constant where it is 2 (the
// automatic choice), so that the block loops unroll.
template <bool kMasking, int kFactor>
std::size_t bin_frame(const Frame& in, Frame& out, int runtime_factor, const InvalidMaskRule& rule,
                      std::uint32_t edge_lsb) {
  const int f = kFactor > 0 ? kFactor : runtime_factor;
  const auto block = static_cast<std::uint32_t>(f * f);
  std::size_t masked = 0;
  for (int v = 0; v < out.height; ++v) {
    std::uint16_t* depth_out = out.depth.data() + out.index(0, v);
    std::uint16_t* amplitude_out = out.amplitude.data() + out.index(0, v);
    for (int u = 0; u < out.width; ++u) {
      BlockSums b;
      for (int dv = 0; dv < f; ++dv) {
        const std::size_t row = in.index(u * f, v * f + dv);
        const std::uint16_t* d = in.depth.data() + row;
        const std::uint16_t* a = in.amplitude.data() + row;
        for (int du = 0; du < f; ++du) masked += add_pixel<kMasking>(b, d[du], a[du], rule);
      }
      write_block(b, block, edge_lsb, depth_out[u], amplitude_out[u]);
    }
  }
  return masked;
}
}  // namespace

std::size_t FrameBinner::apply(const Frame& in, Frame& out) const {
  out.seq = in.seq;
  out.capture_ns = in.capture_ns;
  out.depth_unit_mm = in.depth_unit_mm;
  out.truth = in.truth;
  out.truth_count = in.truth_count;
  const InvalidMaskRule rule = InvalidMaskRule::of(mask_, in.depth_unit_mm);
  const double edge_lsb = std::floor(edge_mm_ / static_cast<double>(in.depth_unit_mm));
  const auto edge = static_cast<std::uint32_t>(std::min(65535.0, edge_lsb));
  if (factor_ == 2)
    return mask_.enabled ? bin_frame<true, 2>(in, out, 2, rule, edge) : bin_frame<false, 2>(in, out, 2, rule, edge);
  return mask_.enabled ? bin_frame<true, 0>(in, out, factor_, rule, edge)
                       : bin_frame<false, 0>(in, out, factor_, rule, edge);
}

}  // namespace respgate
