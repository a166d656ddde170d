#pragma once
// Expected per-pixel depth noise of the camera as a function of amplitude: ToF depth noise
// falls with the modulation amplitude (DESIGN.md, "Noise"); to first order
//   sigma_mm(a) = sigma_mm_at_ref * ref_amplitude / a.
// The defaults match the simulated phantom (6 mm on the couch under the camera, where the
// amplitude is about 3000). For a real camera, measure sigma on a flat board at one amplitude.
#include <algorithm>

namespace respgate {

struct DepthNoiseModel {
  double sigma_mm_at_ref = 6.0;   // depth noise sigma at ref_amplitude
  double ref_amplitude = 3000.0;  // amplitude where sigma_mm_at_ref was measured

  [[nodiscard]] double sigma_mm(double amplitude) const {
    return sigma_mm_at_ref * ref_amplitude / std::max(amplitude, 1.0);
  }

  bool operator==(const DepthNoiseModel&) const = default;
};

}  // namespace respgate
