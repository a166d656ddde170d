#pragma once
// Edge-preserving box mean of the depth, (2 radius + 1)^2 pixels (5x5 by default).
//
// Each valid pixel becomes the mean of the valid pixels in its window whose depth differs
// from its own by at most edge_mm. Invalid pixels (depth 0) neither contribute nor change:
// they stay invalid and are not filled in. The edge test keeps depth edges (torso against
// couch, couch against floor) from being smeared: a pixel on the near side of a step larger
// than edge_mm averages only near-side neighbours, and vice versa, so both sides keep their
// depth up to the edge. Steps smaller than edge_mm are treated as noise and smoothed (a
// slope within the window is averaged symmetrically, so a plane stays a plane away from
// the border of the image and of the valid area). Choose edge_mm about 4 to 5 times the
// noise sigma of the surface of interest.
//
// Integer arithmetic (sums of depth LSB, rounded): the same input gives the same output
// on every machine. Amplitude is not changed. apply() works in place through a scratch
// copy sized at construction: no allocation.
#include <cstdint>
#include <vector>

#include "core/frame.hpp"

namespace respgate {

struct MeanFilterParams {
  bool enabled = true;  // on by default: see core/filters/filter_chain.hpp
  int radius = 2;         // window (2 radius + 1)^2: 2 = 5x5
  double edge_mm = 30.0;  // neighbours differing by more are on the other side of an edge
};

class MeanFilter {
 public:
  MeanFilter(const MeanFilterParams& params, int width, int height);
  // The frame must have the size given at construction (otherwise nothing is done and
  // false is returned).
  bool apply(Frame& frame);

 private:
  MeanFilterParams p_;
  int width_, height_;
  std::vector<std::uint16_t> scratch_;
};

}  // namespace respgate
