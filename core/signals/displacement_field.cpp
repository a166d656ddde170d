#include "core/signals/displacement_field.hpp"

#include <algorithm>

namespace respgate {

void DisplacementField::resize(int width, int height) {
  width_ = width;
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  w_.assign(n, 0.0f);
  wd_.assign(n, 0.0f);
  row_w_.assign(n, 0.0f);
  row_wd_.assign(n, 0.0f);
  col_w_.assign(static_cast<std::size_t>(width), 0.0);
  col_wd_.assign(static_cast<std::size_t>(width), 0.0);
}

void DisplacementField::clear(const PixelRect& rect) {
  if (rect.empty()) return;
  for (int v = rect.row_min; v <= rect.row_max; ++v) {
    std::fill_n(w_.begin() + static_cast<std::ptrdiff_t>(index(rect.col_min, v)), rect.col_max - rect.col_min + 1,
                0.0f);
    std::fill_n(wd_.begin() + static_cast<std::ptrdiff_t>(index(rect.col_min, v)), rect.col_max - rect.col_min + 1,
                0.0f);
  }
}

void DisplacementField::smooth(const PixelRect& rect, int radius) {
  if (rect.empty()) return;
  smooth_rows(rect, radius);
  smooth_columns(rect, radius);
}

void DisplacementField::smooth_rows(const PixelRect& rect, int radius) {
  // Along each row, into row_w_ and row_wd_: a running sum, the pixel radius ahead added and
  // the one behind the window taken away (in that order: the sums' rounding is part of the
  // output).
  const int c0 = rect.col_min, c1 = rect.col_max;
  for (int v = rect.row_min; v <= rect.row_max; ++v) {
    const std::size_t row = index(0, v);
    const float* w = w_.data() + row;
    const float* wd = wd_.data() + row;
    float* out_w = row_w_.data() + row;
    float* out_wd = row_wd_.data() + row;
    double sw = 0.0, swd = 0.0;
    for (int u = c0; u <= std::min(c1, c0 + radius - 1); ++u) {
      sw += w[u];
      swd += wd[u];
    }
    // Two stretches without tests in the loop (the window's leading edge inside the row, its
    // trailing edge not yet; both inside), then the rest with them.
    const int lead_end = c1 - radius;         // last u whose pixel u + radius is in the row
    const int trail_start = c0 + radius + 1;  // first u whose pixel u - radius - 1 is in the row
    int u = c0;
    for (; u <= std::min(lead_end, trail_start - 1); ++u) {
      sw += w[u + radius];
      swd += wd[u + radius];
      out_w[u] = static_cast<float>(sw);
      out_wd[u] = static_cast<float>(swd);
    }
    for (; u >= trail_start && u <= lead_end; ++u) {
      sw += w[u + radius];
      swd += wd[u + radius];
      sw -= w[u - radius - 1];
      swd -= wd[u - radius - 1];
      out_w[u] = static_cast<float>(sw);
      out_wd[u] = static_cast<float>(swd);
    }
    for (; u <= c1; ++u) {
      if (u <= lead_end) {
        sw += w[u + radius];
        swd += wd[u + radius];
      }
      if (u >= trail_start) {
        sw -= w[u - radius - 1];
        swd -= wd[u - radius - 1];
      }
      out_w[u] = static_cast<float>(sw);
      out_wd[u] = static_cast<float>(swd);
    }
  }
}

void DisplacementField::smooth_columns(const PixelRect& rect, int radius) {
  // Along columns, into w_ and wd_: running sums per column, row after row (in memory order);
  // per row one pass over its columns: the row radius below added, the row behind the window
  // taken away, the sums written.
  const auto cols = static_cast<std::size_t>(rect.col_max - rect.col_min + 1);
  double* cw = col_w_.data();
  double* cwd = col_wd_.data();
  std::fill_n(cw, cols, 0.0);
  std::fill_n(cwd, cols, 0.0);
  const auto row_w = [&](int v) { return row_w_.data() + index(rect.col_min, v); };
  const auto row_wd = [&](int v) { return row_wd_.data() + index(rect.col_min, v); };
  for (int v = rect.row_min; v <= std::min(rect.row_max, rect.row_min + radius - 1); ++v) {
    const float* a = row_w(v);
    const float* ad = row_wd(v);
    for (std::size_t c = 0; c < cols; ++c) {
      cw[c] += a[c];
      cwd[c] += ad[c];
    }
  }
  for (int v = rect.row_min; v <= rect.row_max; ++v) {
    const bool has_in = v + radius <= rect.row_max, has_gone = v - radius - 1 >= rect.row_min;
    const float* a = has_in ? row_w(v + radius) : nullptr;
    const float* ad = has_in ? row_wd(v + radius) : nullptr;
    const float* g = has_gone ? row_w(v - radius - 1) : nullptr;
    const float* gd = has_gone ? row_wd(v - radius - 1) : nullptr;
    float* out_w = w_.data() + index(rect.col_min, v);
    float* out_wd = wd_.data() + index(rect.col_min, v);
    if (has_in && has_gone) {
      for (std::size_t c = 0; c < cols; ++c) {
        cw[c] = (cw[c] + a[c]) - g[c];
        cwd[c] = (cwd[c] + ad[c]) - gd[c];
        out_w[c] = static_cast<float>(cw[c]);
        out_wd[c] = static_cast<float>(cwd[c]);
      }
    } else {
      for (std::size_t c = 0; c < cols; ++c) {
        if (has_in) {
          cw[c] += a[c];
          cwd[c] += ad[c];
        }
        if (has_gone) {
          cw[c] -= g[c];
          cwd[c] -= gd[c];
        }
        out_w[c] = static_cast<float>(cw[c]);
        out_wd[c] = static_cast<float>(cwd[c]);
      }
    }
  }
}

}  // namespace respgate
