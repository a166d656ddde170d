#include "core/signals/region_displacement.hpp"

#include <limits>

namespace respgate {

double first_estimate_mm(const DisplacementSums& all, const DisplacementSums& near_last) {
  if (all.u_count == 0) return std::numeric_limits<double>::quiet_NaN();
  const bool majority = all.w_count > 0 ? 2.0 * near_last.w > all.w : 2 * near_last.u_count > all.u_count;
  return (majority ? near_last : all).mean_mm();
}

RegionDisplacement refined_estimate(double first_mm, const DisplacementSums& all, const DisplacementSums& inliers) {
  RegionDisplacement r{first_mm, 0};
  // No inliers at all (cannot happen against their own mean, but for safety): the first
  // estimate stays.
  if (inliers.u_count > 0 && (inliers.w_count > 0 || all.w_count == 0)) r.displacement_mm = inliers.mean_mm();
  r.used = all.w_count > 0 ? inliers.w_count : inliers.u_count;
  return r;
}

}  // namespace respgate
