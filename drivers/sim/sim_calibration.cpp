#include "drivers/sim/sim_calibration.hpp"

#include <chrono>
#include <cmath>

#include "core/camera/ray_table.hpp"
#include "core/geometry/plane_fit.hpp"

namespace respgate {

namespace {
PhantomConfig board_config(const PhantomConfig& camera, double distance_mm, double shift, std::uint64_t seed_offset) {
  PhantomConfig c = camera;
  c.scene = "board";
  c.board_distance_mm = distance_mm;
  c.board_shift_stripes = shift;
  c.realtime_pacing = false;
  c.seed = camera.seed + seed_offset;
  c.stop_after_s = c.garbage_after_s = c.hang_after_s = -1.0;
  return c;
}
}  // namespace

std::optional<DistanceCalibration> calibrate_on_phantom(const SimCalibrationParams& params, std::string& error,
                                                        const std::function<void(int, int)>& progress) {
  if (params.distances_mm.empty() || params.shifts < 1 || params.frames_per_board < 1) {
    error = "no distances, shifts or frames";
    return std::nullopt;
  }
  std::optional<CalibrationBuilder> builder;
  Frame frame;
  const int total = static_cast<int>(params.distances_mm.size()) * params.shifts;
  int done = 0;
  for (const double d : params.distances_mm) {
    for (int s = 0; s < params.shifts; ++s) {
      SimPhantom phantom(board_config(params.camera, d, s, static_cast<std::uint64_t>(done) * 7919U));
      if (!builder) builder.emplace(phantom.intrinsics(), params.build);
      frame.resize(phantom.intrinsics().width, phantom.intrinsics().height);
      builder->begin_board(d, phantom.board_levels());
      for (int f = 0; f < params.frames_per_board; ++f) {
        if (phantom.read(frame, std::chrono::seconds(1)) != ReadStatus::kFrame) {
          error = "the phantom delivered no frame";
          return std::nullopt;
        }
        builder->add_frame(frame);
      }
      builder->end_board();
      ++done;
      if (progress) progress(done, total);
    }
  }
  return builder->build(error);
}

BoardErrorStats measure_board(const PhantomConfig& camera, double distance_mm, double shift_stripes, int frames,
                              const DistanceCalibration* cal) {
  SimPhantom phantom(board_config(camera, distance_mm, shift_stripes, 1'000'003U));
  const RayTable rays(phantom.intrinsics());
  const std::size_t n = static_cast<std::size_t>(rays.width()) * static_cast<std::size_t>(rays.height());
  Frame frame;
  frame.resize(rays.width(), rays.height());
  std::vector<double> sum(n, 0.0);
  std::vector<int> count(n, 0);
  double frame_rms_sum = 0.0;
  int frame_fits = 0;
  for (int f = 0; f < frames; ++f) {
    if (phantom.read(frame, std::chrono::seconds(1)) != ReadStatus::kFrame) break;
    if (cal) cal->apply(frame);
    PlaneAccumulator acc;
    acc.reset(Eigen::Vector3d(0.0, 0.0, distance_mm));
    for (std::size_t i = 0; i < n; ++i) {
      if (frame.depth[i] == 0) continue;
      const double d = frame.depth[i] * static_cast<double>(frame.depth_unit_mm);
      sum[i] += d;
      ++count[i];
      acc.add(rays.ray(i) * static_cast<float>(d));
    }
    if (const auto fit = acc.fit()) {
      frame_rms_sum += fit->rms_mm;
      ++frame_fits;
    }
  }
  BoardErrorStats st;
  PlaneAccumulator acc;
  acc.reset(Eigen::Vector3d(0.0, 0.0, distance_mm));
  for (std::size_t i = 0; i < n; ++i) {
    if (count[i] < 0.8 * frames) continue;
    const double mean = sum[i] / count[i];
    const double err = mean - distance_mm / static_cast<double>(rays.ray(i).z());
    st.mean_signed_error_mm += err;
    st.mean_abs_bias_mm += std::abs(err);
    acc.add(rays.ray(i) * static_cast<float>(mean));
    ++st.pixels;
  }
  if (st.pixels > 0) {
    st.mean_signed_error_mm /= static_cast<double>(st.pixels);
    st.mean_abs_bias_mm /= static_cast<double>(st.pixels);
  }
  if (const auto fit = acc.fit()) st.plane_rms_mm = fit->rms_mm;
  if (frame_fits > 0) st.frame_plane_rms_mm = frame_rms_sum / frame_fits;
  return st;
}

}  // namespace respgate
