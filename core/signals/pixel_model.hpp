#pragma once
// One pixel's model for the region signals (see region_signals.hpp, "Per-pixel model"): its
// unit ray, its reference distance (the surface at zero displacement of its region), the noise
// variance of its displacement and the variance of its residual to the region's displacement,
// learned causally frame by frame.
#include <algorithm>
#include <cstdint>

#include <Eigen/Core>

namespace respgate {

inline constexpr float kMinNoiseVar_mm2 = 0.01f;         // weights stop growing below 0.1 mm of noise
inline constexpr std::uint16_t kMinVarianceSamples = 4;  // before that a pixel's variances are not used
inline constexpr std::uint16_t kMaxModelCount = 60000;   // the counts stop here

struct PixelModel {
  float ray_x = 0, ray_y = 0, ray_z = 0;  // unit ray (camera coordinates), from the first valid sample
  float up = 0;                           // the ray's share along the couch normal (towards the camera)
  float ref_mm = 0;                       // reference radial distance
  float noise_var = 0;                    // of the displacement, mm^2
  float resid_var = 0;                    // of the residual to the region's displacement, mm^2
  float last_resid = 0;
  // Its inverse-variance weight (weight_of), kept with the variance it follows: the scan, the
  // outlier pass and the field each need it for every pixel of every frame, a division each.
  float weight = 0;
  std::uint32_t last_frame = 0;  // frame of the last update
  std::uint16_t count = 0;       // updates of the reference (0: none yet)
  std::uint16_t diff_count = 0;  // updates of noise_var
  std::int8_t region = -1;       // the region whose displacement this pixel follows; -1: static
  std::uint8_t in_estimate = 0;  // 1: its displacement counts (founders at once, others after learning)
  std::uint8_t outlier_run = 0;  // frames in a row it was rejected

  [[nodiscard]] Eigen::Vector3f ray() const { return {ray_x, ray_y, ray_z}; }
};

// The learning's constants of one frame.
struct PixelLearning {
  float beta_min = 1.0f / 32.0f;     // 1 / memory_frames: the running means' shortest memory
  std::uint32_t memory_frames = 32;  // reference_frames (at least 1)
  float k2 = 16.0f;                  // outlier_sigmas^2
  float edge_limit2_mm2 = 900.0f;    // discontinuity_mm^2: the outlier limit while the residual's variance is unknown
  int join_frames = 32;              // a pixel first seen later joins the estimate after this many updates
  std::uint32_t frame = 0;           // frames since the reference

  void set_memory_frames(int frames) {
    memory_frames = static_cast<std::uint32_t>(std::max(1, frames));
    beta_min = 1.0f / static_cast<float>(memory_frames);
  }
};

// A running mean's share of its n-th sample, max(1 / n, beta_min). From n = memory_frames on
// 1 / n rounds to at most beta_min (the division is monotonic), so the division, the costly part
// of the per-pixel update, is only done while the pixel is young.
[[nodiscard]] inline float running_share(std::uint32_t n, const PixelLearning& l) {
  return n >= l.memory_frames ? l.beta_min : 1.0f / static_cast<float>(n);
}

// Inverse-variance weight of a displacement with this noise variance after diff_count
// updates; 0 while its noise is unknown.
[[nodiscard]] inline float noise_weight(std::uint16_t diff_count, float noise_var) {
  return diff_count >= kMinVarianceSamples ? 1.0f / std::max(noise_var, kMinNoiseVar_mm2) : 0.0f;
}

// The pixel's weight: noise_weight of its variance, as learn_inlier last set it.
[[nodiscard]] inline float weight_of(const PixelModel& m) { return m.weight; }

// Squared residual beyond which the pixel's displacement is an outlier: outlier_sigmas of its
// own residual while that is known, else a depth step as large as an occluding edge.
[[nodiscard]] inline float outlier_limit2(const PixelModel& m, const PixelLearning& l) {
  return m.diff_count >= kMinVarianceSamples ? l.k2 * std::max(m.resid_var, kMinNoiseVar_mm2) : l.edge_limit2_mm2;
}

// A pixel's first sample: its ray, and its reference from this sample's distance moved along
// the ray by its region's displacement (up: the ray's share along the couch normal).
void start_pixel_model(PixelModel& m, const Eigen::Vector3f& ray, float up, float distance_mm, float region_mm,
                       int region, bool in_estimate, std::uint32_t frame);

// An inlier sample (its residual to the region's displacement within outlier_limit2): the
// reference moves by a share of the residual, the variances learn from its frame-to-frame change.
// Inline: it runs for most near pixels of every frame.
inline void learn_inlier(PixelModel& m, float resid_mm, int region, const PixelLearning& l) {
  m.outlier_run = 0;
  // The reference learns: a running mean of the sample's distance at zero displacement.
  m.ref_mm -= running_share(m.count + 1u, l) * resid_mm / m.up;
  if (m.count < kMaxModelCount) ++m.count;
  m.region = static_cast<std::int8_t>(region);
  if (!m.in_estimate && m.count >= l.join_frames) m.in_estimate = 1;
  if (m.last_frame + 1 == l.frame) {
    const float diff = resid_mm - m.last_resid;
    if (m.diff_count < kMaxModelCount) ++m.diff_count;
    const float beta_v = running_share(m.diff_count, l);
    m.noise_var += beta_v * (0.5f * diff * diff - m.noise_var);
    const float r2 =
        m.diff_count > kMinVarianceSamples ? std::min(resid_mm * resid_mm, l.k2 * m.resid_var) : resid_mm * resid_mm;
    m.resid_var += beta_v * (r2 - m.resid_var);
    m.weight = noise_weight(m.diff_count, m.noise_var);
  }
  m.last_resid = resid_mm;
  m.last_frame = l.frame;
}

// A rejected sample; the 8th in a row makes the pixel learn its reference again from this
// sample (it was flying when the reference was taken, or the surface there changed), out of
// the estimate until it has learnt.
void count_outlier(PixelModel& m, float distance_mm, float region_mm, int region, const PixelLearning& l);

}  // namespace respgate
