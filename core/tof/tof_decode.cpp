#include "core/tof/tof_decode.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace respgate {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}

TofPixel decode_pixel(double c0, double c1, double c2, double c3, double modulation_hz) {
  const double i = c0 - c2;
  const double q = c3 - c1;
  TofPixel p;
  double phase = std::atan2(q, i);  // (-pi, pi]
  if (phase < 0.0) phase += kTwoPi;
  if (phase >= kTwoPi) phase = 0.0;  // -0 + 2 pi rounding
  p.phase_rad = phase;
  p.amplitude = 0.5 * std::sqrt(i * i + q * q);
  p.offset = 0.25 * (c0 + c1 + c2 + c3);
  p.distance_mm = unambiguous_range_mm(modulation_hz) * phase / kTwoPi;
  return p;
}

TofSamples encode_pixel(double distance_mm, double amplitude, double offset, double modulation_hz) {
  const double phi = kTwoPi * distance_mm / unambiguous_range_mm(modulation_hz);
  TofSamples s{};
  for (int k = 0; k < 4; ++k)
    s.c[k] = offset + amplitude * std::cos(phi + static_cast<double>(k) * 0.5 * std::numbers::pi);
  return s;
}

bool decode(const RawPhaseFrame& raw, const TofDecodeParams& params, Frame& out) {
  const std::size_t n = raw.pixel_count();
  for (const auto& plane : raw.samples)
    if (plane.size() != n) return false;
  if (n != static_cast<std::size_t>(raw.width) * static_cast<std::size_t>(raw.height)) return false;
  if (out.width != raw.width || out.height != raw.height || out.depth.size() != n || out.amplitude.size() != n)
    return false;
  if (!(raw.modulation_hz > 0.0) || !(params.depth_unit_mm > 0.0f)) return false;

  out.seq = raw.seq;
  out.capture_ns = raw.capture_ns;
  out.depth_unit_mm = params.depth_unit_mm;
  const double to_lsb = unambiguous_range_mm(raw.modulation_hz) / kTwoPi / static_cast<double>(params.depth_unit_mm);
  const std::uint16_t sat = params.saturation_level;
  const std::uint16_t* c0 = raw.samples[0].data();
  const std::uint16_t* c1 = raw.samples[1].data();
  const std::uint16_t* c2 = raw.samples[2].data();
  const std::uint16_t* c3 = raw.samples[3].data();
  for (std::size_t k = 0; k < n; ++k) {
    if (c0[k] >= sat || c1[k] >= sat || c2[k] >= sat || c3[k] >= sat) {
      out.depth[k] = 0;
      out.amplitude[k] = 0;
      continue;
    }
    const double i = static_cast<double>(c0[k]) - static_cast<double>(c2[k]);
    const double q = static_cast<double>(c3[k]) - static_cast<double>(c1[k]);
    const double a = 0.5 * std::sqrt(i * i + q * q);
    out.amplitude[k] = static_cast<std::uint16_t>(std::min(a + 0.5, 65535.0));
    if (a < params.min_amplitude || a == 0.0) {
      out.depth[k] = 0;
      continue;
    }
    double phase = std::atan2(q, i);
    if (phase < 0.0) phase += kTwoPi;
    const double lsb = phase * to_lsb + 0.5;
    // 0 is reserved for invalid: a distance that rounds to 0 becomes 1 LSB; one that does
    // not fit (a coarse unit at a low modulation frequency) is invalid.
    out.depth[k] = lsb >= 65535.0 ? std::uint16_t{0} : std::max<std::uint16_t>(static_cast<std::uint16_t>(lsb), 1);
  }
  return true;
}

}  // namespace respgate
