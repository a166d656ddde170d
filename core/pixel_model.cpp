#include "core/pixel_model.hpp"

namespace respgate {

namespace {
constexpr std::uint16_t kMaxCount = 60000;
constexpr std::uint8_t kOutlierFramesToRelearn = 8;
}  // namespace

void start_pixel_model(PixelModel& m, const Eigen::Vector3f& ray, float up, float distance_mm, float region_mm,
                       int region, bool in_estimate, std::uint32_t frame) {
  m.ray_x = ray.x();
  m.ray_y = ray.y();
  m.ray_z = ray.z();
  m.up = up;
  m.ref_mm = distance_mm + region_mm / up;
  m.count = 1;
  m.region = static_cast<std::int8_t>(region);
  m.in_estimate = in_estimate ? 1 : 0;
  m.last_frame = frame;
  m.last_resid = 0.0f;
}

void learn_inlier(PixelModel& m, float resid_mm, int region, const PixelLearning& l) {
  m.outlier_run = 0;
  // The reference learns: a running mean of the sample's distance at zero displacement.
  m.ref_mm -= std::max(1.0f / static_cast<float>(m.count + 1), l.beta_min) * resid_mm / m.up;
  if (m.count < kMaxCount) ++m.count;
  m.region = static_cast<std::int8_t>(region);
  if (!m.in_estimate && m.count >= l.join_frames) m.in_estimate = 1;
  if (m.last_frame + 1 == l.frame) {
    const float diff = resid_mm - m.last_resid;
    if (m.diff_count < kMaxCount) ++m.diff_count;
    const float beta_v = std::max(1.0f / static_cast<float>(m.diff_count), l.beta_min);
    m.noise_var += beta_v * (0.5f * diff * diff - m.noise_var);
    const float r2 =
        m.diff_count > kMinVarianceSamples ? std::min(resid_mm * resid_mm, l.k2 * m.resid_var) : resid_mm * resid_mm;
    m.resid_var += beta_v * (r2 - m.resid_var);
  }
  m.last_resid = resid_mm;
  m.last_frame = l.frame;
}

void count_outlier(PixelModel& m, float distance_mm, float region_mm, int region, const PixelLearning& l) {
  if (++m.outlier_run < kOutlierFramesToRelearn) return;
  const PixelModel old = m;
  m = PixelModel{};
  m.ray_x = old.ray_x;
  m.ray_y = old.ray_y;
  m.ray_z = old.ray_z;
  m.up = old.up;
  m.ref_mm = distance_mm + region_mm / m.up;
  m.count = 1;
  m.region = static_cast<std::int8_t>(region);
  m.last_frame = l.frame;
}

}  // namespace respgate
