#pragma once
// A region's displacement from its points' displacements (see region_signals.hpp, "distance"):
// the inverse-variance weighted mean (unweighted while no point knows its noise), first over
// the points near the region's last displacement unless they are the minority (the whole
// region jumped), then once more over the inliers against that first estimate.
#include <cstdint>

namespace respgate {

struct DisplacementSums {
  double w = 0.0, wd = 0.0;  // weighted (points that know their noise)
  double u = 0.0;            // unweighted
  std::uint32_t w_count = 0, u_count = 0;

  void add(float weight, float delta_mm) {
    u += delta_mm;
    ++u_count;
    if (weight > 0.0f) {
      w += weight;
      wd += static_cast<double>(weight) * delta_mm;
      ++w_count;
    }
  }
  // Weighted mean where any point has a weight, else the unweighted mean (NaN without points).
  [[nodiscard]] double mean_mm() const { return w_count > 0 ? wd / w : u / u_count; }
};

// The first estimate: over the points within an edge step of the last displacement
// (near_last) if they hold the majority of the weight (of the points while none has a
// weight), else over all. NaN without points.
[[nodiscard]] double first_estimate_mm(const DisplacementSums& all, const DisplacementSums& near_last);

struct RegionDisplacement {
  double displacement_mm = 0.0;
  std::uint32_t used = 0;  // the points it was made from
};
// The final estimate over the inliers against the first one; without inliers the first
// estimate stays. Without weighted points, the unweighted mean and count stand in.
[[nodiscard]] RegionDisplacement refined_estimate(double first_mm, const DisplacementSums& all,
                                                  const DisplacementSums& inliers);

}  // namespace respgate
