#pragma once
// Invalid-pixel mask: sets depth to 0 (invalid) where the measurement cannot be trusted:
//   - amplitude below min_amplitude (too little light: noise grows as 1/amplitude),
//   - amplitude at or above saturation_amplitude (a saturated pixel's phase is wrong),
//   - depth outside [min_depth_mm, max_depth_mm] (nothing of interest lies there; also
//     catches wrapped phase beyond the unambiguous range when max is set below it).
// Already invalid pixels (depth 0) stay invalid. Amplitude is left as it is. In place, no
// buffers, no allocation.
#include <cstdint>

#include "core/camera/frame.hpp"

namespace respgate {

struct InvalidMaskParams {
  bool enabled = true;
  std::uint16_t min_amplitude = 40;            // same default as PipelineConfig::min_amplitude
  std::uint16_t saturation_amplitude = 65535;  // at or above: saturated (65535 = only full scale)
  double min_depth_mm = 100.0;                 // closer than any couch set-up
  double max_depth_mm = 7500.0;                // the unambiguous range at 20 MHz

  bool operator==(const InvalidMaskParams&) const = default;
};

// The mask's rule for one depth unit, for whoever judges pixels one by one (the binning).
struct InvalidMaskRule {
  std::uint16_t min_amplitude = 0;
  std::uint16_t saturation_amplitude = 65535;
  std::uint32_t min_depth_lsb = 1, max_depth_lsb = 65535;  // the depth range in LSB, inclusive

  [[nodiscard]] static InvalidMaskRule of(const InvalidMaskParams& params, float depth_unit_mm);
  // Whether a valid pixel (depth != 0) with this amplitude passes.
  [[nodiscard]] bool keeps(std::uint32_t depth_lsb, std::uint16_t amplitude) const {
    return amplitude >= min_amplitude && amplitude < saturation_amplitude && depth_lsb >= min_depth_lsb &&
           depth_lsb <= max_depth_lsb;
  }
};

class InvalidMaskFilter {
 public:
  explicit InvalidMaskFilter(const InvalidMaskParams& params) : p_(params) {}
  // Returns the number of pixels it invalidated (that were valid before).
  std::size_t apply(Frame& frame) const;

 private:
  InvalidMaskParams p_;
};

}  // namespace respgate
