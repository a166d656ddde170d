#pragma once
// Distance calibration on the simulated phantom: board captures for
// core/CalibrationBuilder, and the flat-board error measurement used by respgate-calibrate,
// tests/core/test_tof and tests/bench/bench_calibration. Not for the real-time path.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/tof/distance_calibration.hpp"
#include "drivers/calibration/board_captures.hpp"
#include "drivers/sim/sim_phantom.hpp"

namespace respgate {

struct SimCalibrationParams {
  // The camera (size, optics, noise, raw_phase, intensity_bias_mm, seed); the scene fields are
  // set per capture, realtime_pacing is turned off.
  PhantomConfig camera;
  std::vector<double> distances_mm{1000.0, 1200.0, 1400.0};  // board distances (optical axis)
  int shifts = 8;             // board positions per distance: stripe shifts 0, 1, .. shifts-1
  int frames_per_board = 40;  // averaged per board position
  CalibrationBuildParams build;
};

// The phantom's boards: for each distance (in order) the board shifted by 0, 1, .. shifts-1
// stripes, board i a phantom of its own (seed camera.seed + 7919 i) in the board scene.
class SimBoardCaptures final : public BoardCaptures {
 public:
  explicit SimBoardCaptures(SimCalibrationParams params);
  [[nodiscard]] int count() const override;
  [[nodiscard]] const CameraIntrinsics& intrinsics() const override { return intrinsics_; }
  [[nodiscard]] BoardCapture open(int i) override;
  // The phantom's configuration of board i (what respgate-sim-session is given to record it).
  [[nodiscard]] PhantomConfig board_config(int i) const;

 private:
  SimCalibrationParams params_;
  CameraIntrinsics intrinsics_;
};

// Captures every board (distances x shifts x frames) and builds the calibration
// (SimBoardCaptures through calibrate_from_boards).
// progress (optional) is called after each board with (done, total).
std::optional<DistanceCalibration> calibrate_on_phantom(const SimCalibrationParams& params, std::string& error,
                                                        const std::function<void(int, int)>& progress = {});

// Errors on a flat striped board at distance_mm, from `frames` frames, with the calibration
// applied to every frame when cal is not null. Pixels valid in at least 80 % of the frames.
struct BoardErrorStats {
  double mean_signed_error_mm = 0.0;  // mean over pixels of (temporal mean distance - true distance)
  double mean_abs_bias_mm = 0.0;      // mean over pixels of |temporal mean distance - true distance|
  double plane_rms_mm = 0.0;          // RMS residual of a plane fitted to the temporal-mean surface
  double frame_plane_rms_mm = 0.0;    // plane-fit RMS residual of single frames, averaged
  std::size_t pixels = 0;
};
BoardErrorStats measure_board(const PhantomConfig& camera, double distance_mm, double shift_stripes, int frames,
                              const DistanceCalibration* cal);

}  // namespace respgate
