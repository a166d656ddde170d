#include "drivers/sim/phantom_body.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "drivers/sim/sim_phantom.hpp"

namespace respgate::sim {
namespace {

using Scene = PhantomScene;

// Torso profile table: from the rounded pelvis end to the rounded shoulder end.
constexpr double kProfileMinX_mm = -330.0;
constexpr double kProfileMaxX_mm = 370.0;
constexpr double kProfileStep_mm = 0.5;
constexpr std::size_t kProfileIntervals = 1400;  // (max - min) / step
constexpr double kTorsoHalfWidth_mm = Scene::torso_half_width_mm;

constexpr double kAbdomenHeight_mm = 205.0;
constexpr double kThoraxHeight_mm = 225.0;

// Neck, head and thighs (static).
constexpr double kNeckStartX_mm = 340.0, kNeckEndX_mm = 480.0;
constexpr double kNeckHalfWidth_mm = 60.0, kNeckHeight_mm = 105.0;
constexpr double kHeadCentreX_mm = 520.0, kHeadHalfLength_mm = 100.0;
constexpr double kHeadHalfWidth_mm = 80.0, kHeadHeight_mm = 200.0;
constexpr double kThighCentreY_mm = 90.0, kThighHalfWidth_mm = 95.0, kThighHeight_mm = 150.0;
constexpr double kThighRamp_mm = 40.0;  // thighs grow in beyond the pelvis (no step)
constexpr double kThighEndX_mm = -1100.0;

constexpr double kGradientStep_mm = 0.25;

double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

double quarter_ellipse(double q) { return q >= 1.0 ? 0.0 : std::sqrt(1.0 - q * q); }

// Height of the torso midline at exhale, before the rounding of the ends.
double midline_height_mm(double x_mm) {
  return kAbdomenHeight_mm + (kThoraxHeight_mm - kAbdomenHeight_mm) * smoothstep((x_mm + 30.0) / 150.0);
}

// Rounding of the shoulder and pelvis ends (1 over most of the torso).
double end_taper(double x_mm) {
  if (x_mm > 280.0) return quarter_ellipse((x_mm - 280.0) / (kProfileMaxX_mm - 280.0));
  if (x_mm < -230.0) return quarter_ellipse((-230.0 - x_mm) / (-230.0 - kProfileMinX_mm));
  return 1.0;
}

// sin^2 bump over [x0, x1]: 1 at the centre, zero value and slope at the ends.
double bump(double x_mm, double x0_mm, double x1_mm) {
  if (x_mm <= x0_mm || x_mm >= x1_mm) return 0.0;
  const double s = std::sin(std::numbers::pi * (x_mm - x0_mm) / (x1_mm - x0_mm));
  return s * s;
}

double node_x_mm(std::size_t i) { return kProfileMinX_mm + static_cast<double>(i) * kProfileStep_mm; }

std::size_t node_index(double x_mm) {
  return static_cast<std::size_t>(std::lround((x_mm - kProfileMinX_mm) / kProfileStep_mm));
}

}  // namespace

PhantomBody::PhantomBody()
    : static_profile_(kProfileIntervals + 1),
      thorax_bump_(kProfileIntervals + 1),
      abdomen_bump_(kProfileIntervals + 1),
      profile_(kProfileIntervals + 1) {
  for (std::size_t i = 0; i <= kProfileIntervals; ++i) {
    const double x = node_x_mm(i);
    const double taper = end_taper(x);
    static_profile_[i] = midline_height_mm(x) * taper;
    thorax_bump_[i] = bump(x, Scene::torso_mid_x_mm, Scene::torso_top_x_mm) * taper;
    abdomen_bump_[i] = bump(x, Scene::torso_bottom_x_mm, Scene::torso_mid_x_mm) * taper;
  }
  set_breathing(0.0, 0.0);
  thorax_static_ml_ = integrate_ml(static_profile_, Scene::torso_mid_x_mm, Scene::torso_top_x_mm);
  thorax_ml_per_mm_ = integrate_ml(thorax_bump_, Scene::torso_mid_x_mm, Scene::torso_top_x_mm);
  abdomen_static_ml_ = integrate_ml(static_profile_, Scene::torso_bottom_x_mm, Scene::torso_mid_x_mm);
  abdomen_ml_per_mm_ = integrate_ml(abdomen_bump_, Scene::torso_bottom_x_mm, Scene::torso_mid_x_mm);
}

void PhantomBody::set_breathing(double thorax_mm, double abdomen_mm) {
  for (std::size_t i = 0; i <= kProfileIntervals; ++i)
    profile_[i] = static_profile_[i] + thorax_mm * thorax_bump_[i] + abdomen_mm * abdomen_bump_[i];
}

// The cross-section integrates to S * pi * W / 2 exactly; along X the rendered profile is
// piecewise linear, so the trapezoid rule is exact too. The borders lie on table nodes.
double PhantomBody::integrate_ml(const std::vector<double>& profile, double x0_mm, double x1_mm) const {
  const std::size_t i0 = node_index(x0_mm), i1 = node_index(x1_mm);
  double area_mm2 = 0.0;
  for (std::size_t i = i0; i < i1; ++i) area_mm2 += 0.5 * (profile[i] + profile[i + 1]) * kProfileStep_mm;
  const double volume_mm3 = area_mm2 * std::numbers::pi * kTorsoHalfWidth_mm / 2.0;
  return volume_mm3 / 1000.0;
}

double PhantomBody::thorax_volume_ml(double thorax_mm) const {
  return thorax_static_ml_ + thorax_mm * thorax_ml_per_mm_;
}

double PhantomBody::abdomen_volume_ml(double abdomen_mm) const {
  return abdomen_static_ml_ + abdomen_mm * abdomen_ml_per_mm_;
}

double PhantomBody::torso_mm(double x_mm, double y_mm) const {
  if (x_mm <= kProfileMinX_mm || x_mm >= kProfileMaxX_mm) return 0.0;
  const double yr = y_mm / kTorsoHalfWidth_mm;
  const double across = 1.0 - yr * yr;
  if (across <= 0.0) return 0.0;
  const double f = (x_mm - kProfileMinX_mm) / kProfileStep_mm;
  const std::size_t i = std::min(static_cast<std::size_t>(f), kProfileIntervals - 1);
  const double frac = f - static_cast<double>(i);
  const double s = profile_[i] + frac * (profile_[i + 1] - profile_[i]);
  return s * std::sqrt(across);
}

double PhantomBody::head_and_neck_mm(double x_mm, double y_mm) {
  double h = 0.0;
  if (x_mm > kNeckStartX_mm && x_mm < kNeckEndX_mm) {
    const double yr = y_mm / kNeckHalfWidth_mm;
    if (yr * yr < 1.0) h = kNeckHeight_mm * std::sqrt(1.0 - yr * yr);
  }
  const double xr = (x_mm - kHeadCentreX_mm) / kHeadHalfLength_mm;
  const double yr = y_mm / kHeadHalfWidth_mm;
  const double q = xr * xr + yr * yr;
  if (q < 1.0) h = std::max(h, kHeadHeight_mm * std::sqrt(1.0 - q));
  return h;
}

double PhantomBody::thighs_mm(double x_mm, double y_mm) {
  if (x_mm < kThighEndX_mm) return 0.0;
  // The nearer thigh is the higher one; they overlap a little at the midline.
  const double yr = (std::abs(y_mm) - kThighCentreY_mm) / kThighHalfWidth_mm;
  if (yr * yr >= 1.0) return 0.0;
  const double ramp = smoothstep((Scene::torso_bottom_x_mm - x_mm) / kThighRamp_mm);
  return ramp * kThighHeight_mm * std::sqrt(1.0 - yr * yr);
}

double PhantomBody::height_mm(double x_mm, double y_mm) const {
  const double torso = torso_mm(x_mm, y_mm);
  // Nothing but the torso inside its two halves (keeps their volumes exact).
  if (x_mm > Scene::torso_top_x_mm) return std::max(torso, head_and_neck_mm(x_mm, y_mm));
  if (x_mm < Scene::torso_bottom_x_mm) return std::max(torso, thighs_mm(x_mm, y_mm));
  return torso;
}

Eigen::Vector2d PhantomBody::gradient(double x_mm, double y_mm) const {
  const bool torso_only = x_mm > Scene::torso_bottom_x_mm && x_mm < Scene::torso_top_x_mm;
  const double yr = y_mm / kTorsoHalfWidth_mm;
  const double across = 1.0 - yr * yr;
  if (torso_only && across > 1e-6) {
    // Analytic for the torso: h = S(x) * sqrt(1 - (y/W)^2), S piecewise linear.
    const double f = (x_mm - kProfileMinX_mm) / kProfileStep_mm;
    const std::size_t i = std::min(static_cast<std::size_t>(f), kProfileIntervals - 1);
    const double frac = f - static_cast<double>(i);
    const double ds = profile_[i + 1] - profile_[i];
    const double s = profile_[i] + frac * ds;
    const double e = std::sqrt(across);
    return {ds / kProfileStep_mm * e, -s * yr / (kTorsoHalfWidth_mm * e)};
  }
  const double h = kGradientStep_mm;
  return {(height_mm(x_mm + h, y_mm) - height_mm(x_mm - h, y_mm)) / (2.0 * h),
          (height_mm(x_mm, y_mm + h) - height_mm(x_mm, y_mm - h)) / (2.0 * h)};
}

double PhantomBody::max_height_mm(double thorax_mm, double abdomen_mm) {
  // The midline height is at most kThoraxHeight_mm anywhere and each bump is at most 1.
  return std::max(kThoraxHeight_mm + std::max(thorax_mm, abdomen_mm), kHeadHeight_mm);
}

double PhantomBody::max_half_width_mm() {
  return std::max({kTorsoHalfWidth_mm, kThighCentreY_mm + kThighHalfWidth_mm, kHeadHalfWidth_mm});
}

}  // namespace respgate::sim
