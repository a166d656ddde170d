#pragma once
// The patient's surface as a height field above the couch top (see sim_phantom.hpp for the
// geometry). The torso is S(X) * sqrt(1 - (Y/W)^2) with a longitudinal profile S tabulated
// every 0.5 mm: S = static + d_thorax * bump_thorax + d_abdomen * bump_abdomen. The table is
// refreshed once per frame (1401 multiply-adds), so a height costs one lerp and one sqrt.
// The torso halves hold nothing but the torso, so their volumes are exactly linear in the
// displacements and are integrated once at construction.
#include <vector>

#include <Eigen/Core>

namespace respgate::sim {

class PhantomBody {
 public:
  PhantomBody();

  // Sets the current breathing displacements (mm, >= 0). Does not allocate.
  void set_breathing(double thorax_mm, double abdomen_mm);

  // Height of the body surface above the couch top at (x, y); 0 off the body.
  [[nodiscard]] double height_mm(double x_mm, double y_mm) const;
  // d height / dx and d height / dy (analytic on the torso, central differences elsewhere).
  [[nodiscard]] Eigen::Vector2d gradient(double x_mm, double y_mm) const;
  // Highest point of the surface for displacements up to the given ones.
  [[nodiscard]] static double max_height_mm(double thorax_mm, double abdomen_mm);
  // Half-width of the body's footprint (|Y| beyond it is bare couch).
  [[nodiscard]] static double max_half_width_mm();

  // Exact volumes of the rendered surface over each torso half (ml).
  [[nodiscard]] double thorax_volume_ml(double thorax_mm) const;
  [[nodiscard]] double abdomen_volume_ml(double abdomen_mm) const;

 private:
  [[nodiscard]] double torso_mm(double x_mm, double y_mm) const;
  [[nodiscard]] static double head_and_neck_mm(double x_mm, double y_mm);
  [[nodiscard]] static double thighs_mm(double x_mm, double y_mm);
  [[nodiscard]] double integrate_ml(const std::vector<double>& profile, double x0_mm, double x1_mm) const;

  std::vector<double> static_profile_;
  std::vector<double> thorax_bump_;
  std::vector<double> abdomen_bump_;
  std::vector<double> profile_;  // current
  double thorax_static_ml_ = 0.0, thorax_ml_per_mm_ = 0.0;
  double abdomen_static_ml_ = 0.0, abdomen_ml_per_mm_ = 0.0;
};

}  // namespace respgate::sim
