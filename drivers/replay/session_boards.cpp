#include "drivers/replay/session_boards.hpp"

#include <chrono>
#include <memory>
#include <stdexcept>
#include <utility>

namespace respgate {

namespace {

std::string size_text(const CameraIntrinsics& c) { return std::to_string(c.width) + "x" + std::to_string(c.height); }

std::unique_ptr<ReplaySource> open_session(const std::string& path) {
  ReplayOptions options;
  options.path = path;
  options.realtime_pacing = false;  // the frames, not their timing
  options.loops = 1;
  return std::make_unique<ReplaySource>(options);  // throws naming the path and the reason
}

}  // namespace

SessionBoardCaptures::SessionBoardCaptures(std::vector<BoardSession> sessions) : sessions_(std::move(sessions)) {
  if (sessions_.empty()) throw std::invalid_argument("SessionBoardCaptures: no sessions");
  for (std::size_t i = 0; i < sessions_.size(); ++i) {
    const BoardSession& s = sessions_[i];
    if (!(s.board.stripe_width_mm > 0.0)) throw std::invalid_argument("SessionBoardCaptures: stripe width <= 0");
    const CameraIntrinsics camera = open_session(s.path)->intrinsics();
    if (i == 0) {
      intrinsics_ = camera;
      continue;
    }
    // One calibration is for one camera: every board's pixels must be the same pixels.
    if (camera.width != intrinsics_.width || camera.height != intrinsics_.height)
      throw std::runtime_error("session " + s.path + ": a " + size_text(camera) + " camera, but the first session " +
                               sessions_.front().path + " is " + size_text(intrinsics_) +
                               ": one calibration is for one camera");
    if (!(camera == intrinsics_))
      throw std::runtime_error("session " + s.path +
                               ": its camera model (fx, fy, cx, cy, k1..p2) differs from the "
                               "first session's (" +
                               sessions_.front().path + "): one calibration is for one camera");
  }
}

BoardCapture SessionBoardCaptures::open(int i) {
  const BoardSession& s = sessions_.at(static_cast<std::size_t>(i));
  auto replay = open_session(s.path);
  BoardCapture board;
  board.name = "session " + s.path;
  board.distance_mm = s.board.distance_mm;
  board.levels = striped_board_levels(intrinsics_, s.board);
  current_ = replay.get();
  current_index_ = i;
  board.frames = std::move(replay);
  return board;
}

std::string SessionBoardCaptures::problems_after_reading(int i) {
  if (i != current_index_ || current_ == nullptr) return {};
  // To its end: damage after the frames the calibration used is damage of the session too.
  Frame rest;
  rest.resize(intrinsics_.width, intrinsics_.height);
  while (current_->read(rest, std::chrono::seconds(1)) == ReadStatus::kFrame) {
  }
  if (current_->issues().empty()) return {};
  const recording::ReadIssue& first = current_->issues().front();
  const std::size_t more = current_->issues().size() - 1;
  return "damaged or truncated at byte " + std::to_string(first.offset) + ": " + first.message +
         (more > 0 ? " (and " + std::to_string(more) + " more problems)" : "") +
         "; a calibration rests on whole sessions only";
}

}  // namespace respgate
