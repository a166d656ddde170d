#pragma once
// Portable, deterministic random helpers for the simulator. std::normal_distribution is
// implementation-defined, so the normals are our own (polar) Box-Muller on std::mt19937_64:
// the same seed gives the same frames, bit for bit, with any standard library (and libm).
#include <cmath>
#include <cstdint>

namespace respgate::sim {

// SplitMix64 finaliser: turns (seed, counter) into well-mixed, independent seeds.
[[nodiscard]] inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from the top 53 bits.
[[nodiscard]] inline double uniform01(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1p-53; }

struct NormalPair {
  double first;
  double second;
};

// Two independent standard normals: Marsaglia's polar form of Box-Muller (no sin/cos; a
// 64-bit draw gives a point in the square, 21 % of them are rejected). For the few draws
// of the breathing model; the pixel noise uses NormalTable.
template <typename Rng>
[[nodiscard]] NormalPair normal_pair(Rng& rng) {
  for (;;) {
    const std::uint64_t bits = rng();
    const double x = static_cast<double>(bits >> 32) * 0x1p-31 - 1.0;
    const double y = static_cast<double>(bits & 0xffffffffULL) * 0x1p-31 - 1.0;
    const double s = x * x + y * y;
    if (s > 0.0 && s < 1.0) {
      const double f = std::sqrt(-2.0 * std::log(s) / s);
      return {x * f, y * f};
    }
  }
}

// Standard normal by inverse transform from 16 random bits: the 65536 quantiles
// Phi^-1((k + 0.5) / 65536), |z| <= 4.17. Branch-free and four normals per 64-bit draw,
// which makes per-pixel noise cheap enough for the frame budget (a 200x200 frame needs
// 80000 normals). Built once per process, read-only afterwards (thread-safe).
class NormalTable {
 public:
  static const NormalTable& instance();
  [[nodiscard]] float operator()(std::uint64_t bits16) const { return quantiles_[bits16 & 0xffffU]; }

 private:
  NormalTable();
  float quantiles_[65536];
};

}  // namespace respgate::sim
