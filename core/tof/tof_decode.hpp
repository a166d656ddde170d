#pragma once
// ToF decode: four correlation samples per pixel -> radial distance, amplitude, offset.
//
// Conventions (DESIGN.md, "The method, in facts"):
//   I = c0 - c2, Q = c3 - c1
//   phase     = atan2(Q, I), mapped to [0, 2 pi)
//   amplitude = sqrt(I^2 + Q^2) / 2
//   offset    = (c0 + c1 + c2 + c3) / 4
//   distance  = c / (2 f_mod) * phase / (2 pi)   (radial, along the pixel's ray)
//   unambiguous range = c / (2 f_mod)           (7.4948 m at 20 MHz)
// AMPLITUDE CONVENTION: we divide by 2, so for samples c_k = B + A cos(phi + k pi/2) the
// decoded amplitude is exactly A (the half peak-to-peak swing of the correlation). The seed
// (the dissertation) writes sqrt(I^2 + Q^2) / sqrt(2) instead, which is sqrt(2) = 1.414 times
// ours; amplitude thresholds taken from the seed must be divided by sqrt(2).
// Distances beyond the unambiguous range wrap around to [0, range): the decode cannot tell.
#include <cstdint>

#include "core/camera/frame.hpp"
#include "core/camera/raw_phase_frame.hpp"

namespace respgate {

inline constexpr double kSpeedOfLight_mm_per_s = 299'792'458'000.0;

// c / (2 f_mod), in mm.
[[nodiscard]] inline double unambiguous_range_mm(double modulation_hz) {
  return kSpeedOfLight_mm_per_s / (2.0 * modulation_hz);
}

struct TofDecodeParams {
  // A pixel with any sample >= this is saturated (the ADC clipped): depth 0, amplitude 0.
  std::uint16_t saturation_level = 65535;
  // A pixel whose decoded amplitude is below this is invalid: depth 0 (its amplitude is kept,
  // it is a measurement of how dark the pixel is).
  double min_amplitude = 0.0;
  // The LSB of Frame::depth written by decode(). Distances that do not fit in u16 are invalid.
  float depth_unit_mm = 0.25f;
};

struct TofPixel {
  double phase_rad = 0.0;  // [0, 2 pi)
  double amplitude = 0.0;  // our convention: sqrt(I^2 + Q^2) / 2
  double offset = 0.0;     // (c0 + c1 + c2 + c3) / 4
  double distance_mm = 0.0;
};

// One pixel, no validity checks.
[[nodiscard]] TofPixel decode_pixel(double c0, double c1, double c2, double c3, double modulation_hz);

// The samples a noiseless sensor gives for radial distance d, amplitude a, offset b:
// c_k = b + a cos(phi + k pi/2), phi = 2 pi d / range (the exact inverse of decode_pixel).
struct TofSamples {
  double c[4];
};
[[nodiscard]] TofSamples encode_pixel(double distance_mm, double amplitude, double offset, double modulation_hz);

// Decodes a whole frame into out, which must be sized to raw's width x height (out.resize());
// writes seq, capture_ns, depth_unit_mm, depth (0 = invalid) and amplitude (rounded,
// clamped to 65535; 0 for saturated pixels); leaves the truth fields alone. Does not allocate.
// Returns false, leaving out untouched, if the sizes do not match or the modulation
// frequency is not positive.
bool decode(const RawPhaseFrame& raw, const TofDecodeParams& params, Frame& out);

}  // namespace respgate
