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
//
// How it is fast. The edge test depends on the centre pixel, so the
// window sum is not separable (a box sum with a min/max pre-check would help only where the
// whole window lies within edge_mm; on the phantom that is 42 % of the pixels, the floor's
// and the couch's noise put the rest out of it). Instead every window tap is computed for 8
// pixels at once (SSE2, part of every x86-64; 16 with AVX2 where the CPU has it; a plain loop
// elsewhere), in 16-bit lanes: the
// sum of (d - c) over the kept neighbours is at most (2 radius + 1)^2 edge in magnitude, so
// it fits when that is below 2^15 (the default 25 * 120 LSB does; larger edges take the plain
// per-pixel loop). Borders: the scratch copy has radius columns and rows of zeros (invalid)
// around the image, so the clamped window needs no special case. The time per frame does
// not depend on the content. The output is bit for bit the definition above (tests/core/
// test_filters.cpp compares it with a plain implementation on random frames with holes).
#include <cstdint>
#include <vector>

#include "core/camera/frame.hpp"

namespace respgate {

struct MeanFilterParams {
  bool enabled = true;                  // on by default: see core/filters/filter_chain.hpp
  int radius = 2;                       // window (2 radius + 1)^2: 2 = 5x5
  double edge_mm = 30.0;                // neighbours differing by more are on the other side of an edge
  static constexpr int kMaxRadius = 7;  // MeanFilter clamps radius to [0, kMaxRadius]

  bool operator==(const MeanFilterParams&) const = default;
};

// The widest vector path the filter may take (the CPU's own limit applies too). All give the
// same output; the narrower ones are for CPUs without AVX2 and for the tests that compare them.
enum class MeanFilterVectors { kWidest, kSse2, kNone };

class MeanFilter {
 public:
  MeanFilter(const MeanFilterParams& params, int width, int height,
             MeanFilterVectors vectors = MeanFilterVectors::kWidest);
  // The frame must have the size given at construction (otherwise nothing is done and
  // false is returned).
  bool apply(Frame& frame);

 private:
  // One row by the per-pixel loop over the window (edges too large for 16-bit sums, or no
  // SSE2); v is the image row.
  void row_plain(int v, int edge, std::uint16_t* out) const;
  // One row, 8 pixels at a time (SSE2). check_zero: whether a neighbour of depth 0 could pass
  // the edge test (a valid centre within edge of 0) and has to be excluded explicitly.
  template <bool kCheckZero, int kRadius>
  void row_sse2(int v, int edge, std::uint16_t* out);
  // The same, 16 pixels at a time, where the CPU has AVX2 (checked at construction).
  template <bool kCheckZero, int kRadius>
  void row_avx2(int v, int edge, std::uint16_t* out);
  // The row's means from row_sum_ and row_count_ (centre: the row's first pixel in scratch_),
  // from column u_begin on.
  void divide_row(const std::uint16_t* centre, std::uint16_t* out, int u_begin = 0) const;
  // The same means, 8 pixels at a time (AVX2).
  void divide_row_avx2(const std::uint16_t* centre, std::uint16_t* out) const;

  static constexpr int kLanes = 16;  // pixels per step of the widest path

  MeanFilterParams p_;
  int width_, height_;
  int stride_;  // of scratch_: the row length rounded up to kLanes, + 2 radius
  bool use_avx2_ = false;
  bool use_sse2_ = false;
  std::vector<std::uint16_t> scratch_;    // (height + 2 radius) rows of stride_, zero around the image
  std::vector<std::int16_t> row_sum_;     // per pixel of a row: sum of (d - c) over the kept neighbours
  std::vector<std::uint16_t> row_count_;  // and their count
  // Exact division by a count n in [1, (2 radius + 1)^2] of a value x below 2^24:
  // floor(x / n) = (x * reciprocal_[n]) >> 32 with reciprocal_[n] = ceil(2^32 / n).
  std::vector<std::uint64_t> reciprocal_;
};

}  // namespace respgate
