// A region's displacement from its points (the first estimate, the majority rule, the inlier
// pass) and the displacement field under the volume (window sums against a direct sum).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "core/signals/displacement_field.hpp"
#include "core/signals/region_displacement.hpp"

using namespace respgate;

TEST_CASE("displacement: weighted mean where points have weights, unweighted before") {
  DisplacementSums s;
  s.add(0.0f, 1.0f);
  s.add(0.0f, 3.0f);
  CHECK(s.mean_mm() == 2.0);
  s.add(1.0f, 10.0f);
  s.add(3.0f, 2.0f);
  CHECK(s.mean_mm() == Approx(4.0));  // (10 + 6) / 4: only the weighted ones
  CHECK(s.u_count == 4);
  CHECK(s.w_count == 2);
  CHECK(std::isnan(DisplacementSums{}.mean_mm()));
}

TEST_CASE("displacement: the points near the last displacement decide unless they are the minority") {
  DisplacementSums all, near_last;
  for (int k = 0; k < 8; ++k) {
    all.add(1.0f, 1.0f);
    near_last.add(1.0f, 1.0f);
  }
  for (int k = 0; k < 2; ++k) all.add(1.0f, 60.0f);  // flying pixels, far off
  CHECK(first_estimate_mm(all, near_last) == Approx(1.0));
  // The whole region jumped (a cough): the points near the last value are the minority.
  DisplacementSums few;
  few.add(1.0f, 1.0f);
  CHECK(first_estimate_mm(all, few) == Approx(all.mean_mm()));
  CHECK(std::isnan(first_estimate_mm(DisplacementSums{}, DisplacementSums{})));
}

TEST_CASE("displacement: the refined estimate is the inliers' mean; without inliers the first stays") {
  DisplacementSums all, inliers;
  all.add(2.0f, 5.0f);
  all.add(2.0f, 40.0f);
  inliers.add(2.0f, 5.0f);
  const RegionDisplacement r = refined_estimate(22.5, all, inliers);
  CHECK(r.displacement_mm == Approx(5.0));
  CHECK(r.used == 1);
  const RegionDisplacement none = refined_estimate(22.5, all, DisplacementSums{});
  CHECK(none.displacement_mm == 22.5);
  CHECK(none.used == 0);
  DisplacementSums unweighted_all, unweighted_in;  // the first frames: counts of all points
  unweighted_all.add(0.0f, 1.0f);
  unweighted_all.add(0.0f, 3.0f);
  unweighted_in.add(0.0f, 1.0f);
  unweighted_in.add(0.0f, 3.0f);
  const RegionDisplacement u = refined_estimate(2.0, unweighted_all, unweighted_in);
  CHECK(u.displacement_mm == 2.0);
  CHECK(u.used == 2);
}

TEST_CASE("displacement field: window sums equal a direct sum over the clipped window") {
  constexpr int w = 23, h = 17, radius = 3;
  const PixelRect rect{2, 14, 3, 20};
  DisplacementField field;
  field.resize(w, h);
  field.clear(rect);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<float> value(0.0f, 4.0f);
  std::vector<float> weight(w * h, 0.0f), weighted(w * h, 0.0f);
  for (int v = rect.row_min; v <= rect.row_max; ++v)
    for (int u = rect.col_min; u <= rect.col_max; ++u) {
      if ((u * 7 + v * 3) % 5 == 0) continue;  // some pixels without a weight
      const auto i = static_cast<std::size_t>(v * w + u);
      weight[i] = value(rng);
      weighted[i] = weight[i] * (value(rng) - 2.0f);
      field.set(i, weight[i], weighted[i]);
    }
  field.smooth(rect, radius);
  for (int v = rect.row_min; v <= rect.row_max; ++v)
    for (int u = rect.col_min; u <= rect.col_max; ++u) {
      double sw = 0.0, swd = 0.0;
      for (int y = std::max(rect.row_min, v - radius); y <= std::min(rect.row_max, v + radius); ++y)
        for (int x = std::max(rect.col_min, u - radius); x <= std::min(rect.col_max, u + radius); ++x) {
          sw += weight[static_cast<std::size_t>(y * w + x)];
          swd += weighted[static_cast<std::size_t>(y * w + x)];
        }
      const auto i = static_cast<std::size_t>(v * w + u);
      INFO("pixel " << u << "," << v);
      CHECK(field.weight(i) == Approx(sw).epsilon(1e-5));
      CHECK(field.weighted_mm(i) == Approx(swd).epsilon(1e-4).margin(1e-4));
    }
}
