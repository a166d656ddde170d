// The per-pixel model on its own: the reference learns as a running mean, the noise variance
// from frame-to-frame differences, weights and outlier limits follow, and 8 rejections in a
// row make the pixel learn its reference again.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "core/signals/pixel_model.hpp"

using namespace respgate;

namespace {
PixelLearning learning_at(std::uint32_t frame) {
  PixelLearning l;
  l.set_memory_frames(32);
  l.k2 = 16.0f;
  l.edge_limit2_mm2 = 900.0f;
  l.join_frames = 32;
  l.frame = frame;
  return l;
}
// A ray straight down the couch normal (up share 1): residuals are distances.
const Eigen::Vector3f kRay(0.0f, 0.0f, 1.0f);
}  // namespace

TEST_CASE("pixel model: the first sample fixes the ray and the reference at the region's displacement") {
  PixelModel m;
  start_pixel_model(m, kRay, 0.5f, 1000.0f, 2.0f, 3, false, 1);
  CHECK(m.count == 1);
  CHECK(m.region == 3);
  CHECK(m.in_estimate == 0);
  CHECK(m.ref_mm == 1004.0f);                          // 2 mm along the normal: 4 mm along a ray at up share 0.5
  CHECK(weight_of(m) == 0.0f);                         // noise unknown
  CHECK(outlier_limit2(m, learning_at(1)) == 900.0f);  // an edge step
}

TEST_CASE("pixel model: reference, noise variance and weight learn from inlier samples") {
  PixelModel m;
  start_pixel_model(m, kRay, 1.0f, 1000.0f, 0.0f, 0, true, 1);
  std::mt19937_64 rng(1);
  std::normal_distribution<float> noise(0.0f, 2.0f);  // 2 mm of noise about a surface 1 mm nearer
  for (std::uint32_t f = 2; f < 400; ++f) {
    const float distance_mm = 999.0f + noise(rng);
    const float resid = (m.ref_mm - distance_mm) * m.up;  // its displacement; the region's is 0
    learn_inlier(m, resid, 0, learning_at(f));
    // The kept weight follows every update of the variance it is made from.
    REQUIRE(weight_of(m) == noise_weight(m.diff_count, m.noise_var));
  }
  // The reference moved towards the samples (running mean over about 32 frames).
  CHECK(m.ref_mm == Approx(999.0).margin(0.6));
  CHECK(std::sqrt(m.noise_var) == Approx(2.0).epsilon(0.25));
  CHECK(weight_of(m) == Approx(1.0f / m.noise_var));
  CHECK(outlier_limit2(m, learning_at(400)) == Approx(16.0f * m.resid_var));
  CHECK(m.in_estimate == 1);
}

TEST_CASE("pixel model: a pixel first seen later joins the estimate after join_frames updates") {
  PixelModel m;
  start_pixel_model(m, kRay, 1.0f, 1000.0f, 0.0f, 0, false, 1);
  std::uint32_t f = 2;
  for (; m.in_estimate == 0 && f < 100; ++f) learn_inlier(m, 0.0f, 0, learning_at(f));
  CHECK(m.count == 32);
}

TEST_CASE("pixel model: 8 outliers in a row relearn the reference from the sample") {
  PixelModel m;
  start_pixel_model(m, kRay, 1.0f, 1000.0f, 0.0f, 0, true, 1);
  for (std::uint32_t f = 2; f < 20; ++f) learn_inlier(m, 0.1f * static_cast<float>(f % 3), 0, learning_at(f));
  for (int k = 0; k < 7; ++k) {
    count_outlier(m, 950.0f, 0.0f, 0, learning_at(20 + static_cast<std::uint32_t>(k)));
    CHECK(m.count > 1);  // still the old reference
  }
  count_outlier(m, 950.0f, 1.0f, 0, learning_at(27));
  CHECK(m.count == 1);
  CHECK(m.ref_mm == 951.0f);
  CHECK(m.in_estimate == 0);
  CHECK(m.ray_z == 1.0f);
  CHECK(m.up == 1.0f);
  CHECK(m.diff_count == 0);
  CHECK(weight_of(m) == 0.0f);  // its noise unknown again
}

TEST_CASE("pixel model: a running mean's share is max(1 / n, beta_min), also where it skips the division") {
  for (const int frames : {1, 2, 3, 7, 32, 33, 100, 1000}) {
    PixelLearning l;
    l.set_memory_frames(frames);
    for (std::uint32_t n = 1; n <= 70000; ++n) {
      const float expected = std::max(1.0f / static_cast<float>(n), l.beta_min);
      REQUIRE(running_share(n, l) == expected);
    }
  }
}
