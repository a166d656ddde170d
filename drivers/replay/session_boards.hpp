#pragma once
// The boards of a distance calibration from recorded session files (.rgrec) of a camera, one
// session per board: the striped board (core/tof: StripedBoard) at a distance the operator
// measured, its frames as the session recorded them (FRAME records, or RAW_PHASE records
// decoded as a replay decodes them). The level map is computed from the session header's
// camera model and the board's description: the session format carries no board metadata.
#include <string>
#include <vector>

#include "drivers/calibration/board_captures.hpp"
#include "drivers/replay/replay_source.hpp"

namespace respgate {

struct BoardSession {
  std::string path;
  StripedBoard board;
};

class SessionBoardCaptures final : public BoardCaptures {
 public:
  // Opens every session's header now, so that a file that is missing or unreadable, or whose
  // camera is not the first session's (size or model), is refused before any board is read:
  // std::runtime_error naming the file and the problem (both sizes). An empty list, or a board
  // of stripe width <= 0, is std::invalid_argument (the tool's option checks come first).
  explicit SessionBoardCaptures(std::vector<BoardSession> sessions);
  [[nodiscard]] int count() const override { return static_cast<int>(sessions_.size()); }
  [[nodiscard]] const CameraIntrinsics& intrinsics() const override { return intrinsics_; }
  [[nodiscard]] BoardCapture open(int i) override;
  // The damaged or truncated records the replay of board i met (ReplaySource::issues()).
  [[nodiscard]] std::string problems_after_reading(int i) override;

 private:
  std::vector<BoardSession> sessions_;
  CameraIntrinsics intrinsics_;
  ReplaySource* current_ = nullptr;  // board current_index_'s, owned by its BoardCapture
  int current_index_ = -1;
};

}  // namespace respgate
