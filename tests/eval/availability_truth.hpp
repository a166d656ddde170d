#pragma once
// What the gate could do, judged from a run's truth (the abdomen's mean rise, one value per
// frame): the truth's end-exhale level around each frame, and whether its breathing is regular.
//   end-exhale level: the median of the lowest values of the truth's cycles that ended in the
//   30 s before the frame, as a gate's baseline follows the ends of exhale it has seen (before
//   the first cycle has ended: the 5th percentile of the truth within 15 s either side);
//   regular: cycles run from one rise through 60 % of the local range (5th to 95th percentile)
//   to the next, after a fall below 40 %; a cycle is regular when its period and its peak
//   (above the level) lie within 30 % of the medians of the 11 cycles around it. Frames in
//   irregular cycles (a breath hold is one long cycle) are irregular; frames before the first
//   cycle and after the last complete one count as regular (so the achievable share they give
//   is an upper bound).
#include <vector>

namespace respgate::eval {

struct TruthJudgement {
  std::vector<double> end_exhale_level;   // per frame
  std::vector<bool> regular;              // per frame
  std::vector<std::size_t> cycle_starts;  // frames where the truth's cycles rise through 60 %
};

[[nodiscard]] TruthJudgement judge_truth(const std::vector<double>& truth, double frame_rate_hz);

}  // namespace respgate::eval
