#pragma once
// Where the boards of a distance calibration come from. A board capture is a striped board
// (core/tof/distance_calibration.hpp: StripedBoard) at a known distance, the grey level each
// pixel sees, and the frames the camera took of it. Two kinds of captures give them: the
// simulated phantom's board scene (drivers/sim/sim_calibration.hpp: SimBoardCaptures) and
// recorded session files of a camera, one per board (drivers/replay/session_boards.hpp:
// SessionBoardCaptures). calibrate_from_boards() builds the calibration from either in the
// same way, so that the same frames give the same file.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/tof/distance_calibration.hpp"
#include "drivers/frame_source.hpp"

namespace respgate {

struct BoardCapture {
  std::string name;  // in messages: the session file, or the phantom's board and shift
  double distance_mm = 0.0;
  std::vector<std::int8_t> levels;      // grey level per pixel (the level map of begin_board)
  std::unique_ptr<FrameSource> frames;  // the board's frames, in order, unpaced
};

class BoardCaptures {
 public:
  virtual ~BoardCaptures() = default;
  [[nodiscard]] virtual int count() const = 0;
  // The camera model of every board (the calibration's rays: true distance = D / ray z).
  [[nodiscard]] virtual const CameraIntrinsics& intrinsics() const = 0;
  // Board i of 0..count()-1, opened now. Throws std::runtime_error naming the board (its file)
  // and the problem.
  [[nodiscard]] virtual BoardCapture open(int i) = 0;
  // After the frames of board i were read: what was wrong with them (damaged or truncated
  // records), "" when nothing was.
  [[nodiscard]] virtual std::string problems_after_reading(int i) { return (void)i, std::string(); }
};

// Every board in order: frames_per_board frames each (a board with fewer is refused, by name),
// into core's CalibrationBuilder. progress (optional) after each board with (done, total).
// nullopt with error naming the board and the problem; CalibrationBuilder's own refusals
// (std::invalid_argument, a level map or distance it cannot use) are reported the same way.
[[nodiscard]] std::optional<DistanceCalibration> calibrate_from_boards(
    BoardCaptures& boards, const CalibrationBuildParams& build, int frames_per_board, std::string& error,
    const std::function<void(int, int)>& progress = {});

}  // namespace respgate
