#include "drivers/calibration/board_captures.hpp"

#include <chrono>
#include <stdexcept>

namespace respgate {

std::optional<DistanceCalibration> calibrate_from_boards(BoardCaptures& boards, const CalibrationBuildParams& build,
                                                         int frames_per_board, std::string& error,
                                                         const std::function<void(int, int)>& progress) {
  if (boards.count() < 1 || frames_per_board < 1) {
    error = "no boards or no frames per board";
    return std::nullopt;
  }
  std::optional<CalibrationBuilder> builder;
  Frame frame;
  const int total = boards.count();
  for (int i = 0; i < total; ++i) {
    BoardCapture board;
    try {
      board = boards.open(i);
      if (!builder) builder.emplace(boards.intrinsics(), build);
      builder->begin_board(board.distance_mm, board.levels);
    } catch (const std::exception& e) {
      error = board.name.empty() ? std::string(e.what()) : board.name + ": " + e.what();
      return std::nullopt;
    }
    const CameraIntrinsics& camera = board.frames->intrinsics();
    frame.resize(camera.width, camera.height);
    for (int f = 0; f < frames_per_board; ++f) {
      const ReadStatus status = board.frames->read(frame, std::chrono::seconds(1));
      if (status == ReadStatus::kFrame && builder->add_frame(frame)) continue;
      error = board.name + ": " +
              (status == ReadStatus::kEnd
                   ? std::to_string(f) + " frames, " + std::to_string(frames_per_board) + " are needed (--frames)"
                   : "frame " + std::to_string(f + 1) + " not delivered, or not of the camera's size");
      // Why there were too few, when the source knows (a truncated file).
      if (const std::string problems = boards.problems_after_reading(i); !problems.empty()) error += "; " + problems;
      return std::nullopt;
    }
    if (const std::string problems = boards.problems_after_reading(i); !problems.empty()) {
      error = board.name + ": " + problems;
      return std::nullopt;
    }
    builder->end_board();
    if (progress) progress(i + 1, total);
  }
  return builder->build(error);
}

}  // namespace respgate
