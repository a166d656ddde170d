#pragma once
// The simulated camera's amplitude model, shared by the phantom (sim_phantom.cpp) and the
// checkerboard views (sim_checkerboard.cpp): amplitude = kAmplitudeScale * albedo *
// cos(incidence) / (d / 1 m)^2, noise sigma = kAmplitudeNoisePerSqrt * sqrt(amplitude);
// the reference amplitude (depth noise is given there) is the couch's under the camera.
namespace respgate::sim {

inline constexpr double kAmplitudeScale = 10000.0;
inline constexpr double kAlbedoCouch = 0.5;
inline constexpr double kMinValidAmplitudeShare = 0.05;  // of the reference amplitude
inline constexpr double kAmplitudeNoisePerSqrt = 1.0;    // shot-noise-like amplitude sigma = sqrt(a)

}  // namespace respgate::sim
