#include "drivers/sim/sim_calibration.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <utility>

#include "core/camera/ray_table.hpp"
#include "core/geometry/plane_fit.hpp"

namespace respgate {

namespace {
PhantomConfig phantom_board_config(const PhantomConfig& camera, double distance_mm, double shift,
                                   std::uint64_t seed_offset) {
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

SimBoardCaptures::SimBoardCaptures(SimCalibrationParams params)
    // The camera's optics do not depend on the scene.
    : params_(std::move(params)),
      intrinsics_(SimPhantom(phantom_board_config(params_.camera, 1200.0, 0.0, 0)).intrinsics()) {}

int SimBoardCaptures::count() const { return static_cast<int>(params_.distances_mm.size()) * params_.shifts; }

PhantomConfig SimBoardCaptures::board_config(int i) const {
  const double d = params_.distances_mm.at(static_cast<std::size_t>(i / params_.shifts));
  return phantom_board_config(params_.camera, d, i % params_.shifts, static_cast<std::uint64_t>(i) * 7919U);
}

BoardCapture SimBoardCaptures::open(int i) {
  const PhantomConfig c = board_config(i);
  auto phantom = std::make_unique<SimPhantom>(c);
  BoardCapture board;
  board.name = "phantom board at " + std::to_string(static_cast<int>(c.board_distance_mm)) + " mm, shift " +
               std::to_string(static_cast<int>(c.board_shift_stripes));
  board.distance_mm = c.board_distance_mm;
  board.levels = phantom->board_levels();
  board.frames = std::move(phantom);
  return board;
}

std::optional<DistanceCalibration> calibrate_on_phantom(const SimCalibrationParams& params, std::string& error,
                                                        const std::function<void(int, int)>& progress) {
  if (params.distances_mm.empty() || params.shifts < 1 || params.frames_per_board < 1) {
    error = "no distances, shifts or frames";
    return std::nullopt;
  }
  SimBoardCaptures boards(params);
  return calibrate_from_boards(boards, params.build, params.frames_per_board, error, progress);
}

BoardErrorStats measure_board(const PhantomConfig& camera, double distance_mm, double shift_stripes, int frames,
                              const DistanceCalibration* cal) {
  SimPhantom phantom(phantom_board_config(camera, distance_mm, shift_stripes, 1'000'003U));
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
