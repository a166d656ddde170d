#include "core/signals/pixel_model.hpp"

namespace respgate {

namespace {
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
