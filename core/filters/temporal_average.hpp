#pragma once
// Temporal average of the depth over the last `frames` frames, per pixel.
//
// A valid pixel becomes the mean of the valid samples of its window (the current one
// included); an invalid pixel stays invalid (the history never fills it in), and invalid
// samples do not count. Noise falls by sqrt(frames) on a still surface. The price is delay:
// a moving surface is seen (frames - 1) / 2 frame periods late (75 ms for 4 frames at
// 20 Hz), which the gate's timing budget (TG-142: 100 ms for the whole chain) has to carry;
// hence it is off by default.
//
// Scene changes: when the current depth differs from the mean of the pixel's previous
// samples by more than reset_mm (the patient or the couch moved there, or a flying pixel
// hit it), that pixel's history is dropped and it restarts from the current sample, so a
// step is followed at once instead of being ramped over `frames` frames. reset_mm = 0 never
// resets. reset() drops the whole history (the chain calls it on a jump in the frame
// sequence).
//
// State: a ring of `frames` depth planes (u16) and per-pixel integer sums, sized at
// construction; apply() is O(1) per pixel and does not allocate.
#include <cstdint>
#include <vector>

#include "core/camera/frame.hpp"

namespace respgate {

struct TemporalAverageParams {
  bool enabled = false;
  int frames = 4;
  double reset_mm = 50.0;  // per-pixel scene change; 0 = never (choose ~5x the noise sigma or more)
  static constexpr int kMaxFrames = 64;

  bool operator==(const TemporalAverageParams&) const = default;
};

class TemporalAverageFilter {
 public:
  TemporalAverageFilter(const TemporalAverageParams& params, int width, int height);
  // The frame must have the size given at construction (otherwise nothing is done and
  // false is returned).
  bool apply(Frame& frame);
  void reset();

 private:
  TemporalAverageParams p_;
  int width_, height_;
  std::size_t n_;
  std::vector<std::uint16_t> ring_;  // frames planes; plane head_ is the oldest
  std::vector<std::uint32_t> sum_;
  std::vector<std::uint8_t> count_;
  int head_ = 0;
};

}  // namespace respgate
