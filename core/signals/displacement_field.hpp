#pragma once
// The displacement field under the volume (see region_signals.hpp, "volume"): per pixel, the
// sums of its neighbours' weights and weighted displacements over (2R+1)^2 pixels, so that
// sum(w d) / sum(w) is their inverse-variance weighted mean. Separable running sums (in
// double), only over a rectangle of the image.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace respgate {

struct PixelRect {  // inclusive
  int row_min = 0, row_max = -1, col_min = 0, col_max = -1;
  [[nodiscard]] bool empty() const { return row_max < row_min || col_max < col_min; }
};

class DisplacementField {
 public:
  // Sized once per camera size (allocates); the other calls do not allocate.
  void resize(int width, int height);
  // Zero weights inside the rectangle (the pixels without a usable displacement keep them).
  void clear(const PixelRect& rect);
  void set(std::size_t i, float weight, float weighted_mm) {
    w_[i] = weight;
    wd_[i] = weighted_mm;
  }
  // The window sums over (2 radius + 1)^2 pixels, clipped at the rectangle, replace the values.
  void smooth(const PixelRect& rect, int radius);
  [[nodiscard]] float weight(std::size_t i) const { return w_[i]; }
  [[nodiscard]] float weighted_mm(std::size_t i) const { return wd_[i]; }

 private:
  void smooth_rows(const PixelRect& rect, int radius);
  void smooth_columns(const PixelRect& rect, int radius);
  [[nodiscard]] std::size_t index(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u);
  }

  int width_ = 0;
  std::vector<float> w_, wd_, row_w_, row_wd_;
  std::vector<double> col_w_, col_wd_;
};

}  // namespace respgate
