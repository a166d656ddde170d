#include "core/filters/mean_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace respgate {

MeanFilter::MeanFilter(const MeanFilterParams& params, int width, int height, MeanFilterVectors vectors)
    : p_(params), width_(std::max(width, 0)), height_(std::max(height, 0)) {
  p_.radius = std::clamp(p_.radius, 0, MeanFilterParams::kMaxRadius);
  const int r = p_.radius, side = 2 * r + 1;
  const int row = (width_ + kLanes - 1) / kLanes * kLanes;
  stride_ = row + 2 * r;
  scratch_.assign(static_cast<std::size_t>(stride_) * static_cast<std::size_t>(height_ + 2 * r), std::uint16_t{0});
  row_sum_.assign(static_cast<std::size_t>(row), std::int16_t{0});
  row_count_.assign(static_cast<std::size_t>(row), std::uint16_t{0});
  reciprocal_.assign(static_cast<std::size_t>(side * side + 1), 0U);
  for (std::uint64_t n = 1; n < reciprocal_.size(); ++n) reciprocal_[n] = ((std::uint64_t{1} << 32) + n - 1) / n;
#if defined(__x86_64__)
  use_avx2_ = vectors == MeanFilterVectors::kWidest && __builtin_cpu_supports("avx2");
#endif
#if defined(__SSE2__)
  use_sse2_ = vectors != MeanFilterVectors::kNone;
#endif
}

void MeanFilter::row_plain(int v, int edge, std::uint16_t* out) const {
  const int r = p_.radius;
  const auto stride = static_cast<std::size_t>(stride_);
  const std::uint16_t* centre =
      scratch_.data() + static_cast<std::size_t>(v + r) * stride + static_cast<std::size_t>(r);
  for (int u = 0; u < width_; ++u) {
    const int c = centre[u];
    if (c == 0) continue;  // invalid stays invalid (out is already 0 there)
    std::uint32_t sum = 0, count = 0;
    // The window's top-left in the padded scratch: rows v .. v + 2r, columns u .. u + 2r.
    const std::uint16_t* top = scratch_.data() + static_cast<std::size_t>(v) * stride + static_cast<std::size_t>(u);
    for (int y = 0; y <= 2 * r; ++y) {
      const std::uint16_t* row = top + static_cast<std::size_t>(y) * stride;
      for (int x = 0; x <= 2 * r; ++x) {
        // Branch-free: |d - c| <= edge as one unsigned compare; invalid (0) never counts.
        const int d = row[x];
        const std::uint32_t ok =
            (d != 0) & (static_cast<std::uint32_t>(d - c + edge) <= static_cast<std::uint32_t>(2 * edge));
        sum += ok * static_cast<std::uint32_t>(d);
        count += ok;
      }
    }
    // count >= 1 (the centre itself); rounded to the nearest LSB, never 0.
    out[u] = static_cast<std::uint16_t>((sum + count / 2) / count);
  }
}

#if defined(__SSE2__)
template <bool kCheckZero, int kRadius>
void MeanFilter::row_sse2(int v, int edge, std::uint16_t* out) {
  // kRadius >= 0: the radius known at compile time (the taps unrolled), else p_.radius.
  const int r = kRadius >= 0 ? kRadius : p_.radius, side = 2 * r + 1;
  const auto stride = static_cast<std::size_t>(stride_);
  const std::uint16_t* top = scratch_.data() + static_cast<std::size_t>(v) * stride;  // window row 0 of pixel 0
  const std::uint16_t* centre = top + static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(r);
  const __m128i zero = _mm_setzero_si128();
  const __m128i edge_v = _mm_set1_epi16(static_cast<short>(edge));
  for (int u = 0; u < width_; u += 8) {
    const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(centre + u));
    __m128i sum = zero, count = zero;
    for (int y = 0; y < side; ++y) {
      const std::uint16_t* row = top + static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(u);
      for (int x = 0; x < side; ++x) {
        const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x));
        // |d - c| <= edge, unsigned and saturating: exact for any pair of u16.
        const __m128i diff = _mm_or_si128(_mm_subs_epu16(d, c), _mm_subs_epu16(c, d));
        __m128i ok = _mm_cmpeq_epi16(_mm_subs_epu16(diff, edge_v), zero);
        if constexpr (kCheckZero) ok = _mm_andnot_si128(_mm_cmpeq_epi16(d, zero), ok);
        // d - c of a kept neighbour is within +-edge; their sum within +-(2r+1)^2 edge < 2^15.
        sum = _mm_add_epi16(sum, _mm_and_si128(ok, _mm_sub_epi16(d, c)));
        count = _mm_sub_epi16(count, ok);  // ok is -1 where kept
      }
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(row_sum_.data() + u), sum);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(row_count_.data() + u), count);
  }
  divide_row(centre, out);
}
#endif

#if defined(__x86_64__)
// The same taps as row_sse2, 16 pixels at a time; compiled for AVX2 alone and called only
// where the CPU has it (the integer lanes give the same output bit for bit).
template <bool kCheckZero, int kRadius>
__attribute__((target("avx2"))) void MeanFilter::row_avx2(int v, int edge, std::uint16_t* out) {
  const int r = kRadius >= 0 ? kRadius : p_.radius, side = 2 * r + 1;
  const auto stride = static_cast<std::size_t>(stride_);
  const std::uint16_t* top = scratch_.data() + static_cast<std::size_t>(v) * stride;
  const std::uint16_t* centre = top + static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(r);
  const __m256i zero = _mm256_setzero_si256();
  const __m256i edge_v = _mm256_set1_epi16(static_cast<short>(edge));
  for (int u = 0; u < width_; u += 16) {
    const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(centre + u));
    __m256i sum = zero, count = zero;
    for (int y = 0; y < side; ++y) {
      const std::uint16_t* row = top + static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(u);
      for (int x = 0; x < side; ++x) {
        const __m256i d = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row + x));
        const __m256i diff = _mm256_or_si256(_mm256_subs_epu16(d, c), _mm256_subs_epu16(c, d));
        __m256i ok = _mm256_cmpeq_epi16(_mm256_subs_epu16(diff, edge_v), zero);
        if constexpr (kCheckZero) ok = _mm256_andnot_si256(_mm256_cmpeq_epi16(d, zero), ok);
        sum = _mm256_add_epi16(sum, _mm256_and_si256(ok, _mm256_sub_epi16(d, c)));
        count = _mm256_sub_epi16(count, ok);
      }
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(row_sum_.data() + u), sum);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(row_count_.data() + u), count);
  }
  divide_row_avx2(centre, out);
}

// divide_row's floor((total + n / 2) / n) for 8 pixels at once. The per-pixel 64-bit multiply
// has no 8-lane form; a float quotient does: total and n are below 2^24 (exact in float) and the
// quotient's rounding is below 1, so its truncation is the floor or one off, and the remainder
// corrects it by one step.
__attribute__((target("avx2"))) void MeanFilter::divide_row_avx2(const std::uint16_t* centre,
                                                                 std::uint16_t* out) const {
  const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);
  int u = 0;
  for (; u + 8 <= width_; u += 8) {
    const auto load8 = [u](const auto* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + u)); };
    const __m256i c = _mm256_cvtepu16_epi32(load8(centre));
    // n >= 1 at valid pixels; at invalid ones (n may be 0) the result is discarded.
    const __m256i n = _mm256_max_epi32(_mm256_cvtepu16_epi32(load8(row_count_.data())), one);
    const __m256i total = _mm256_add_epi32(_mm256_mullo_epi32(n, c), _mm256_cvtepi16_epi32(load8(row_sum_.data())));
    const __m256i x = _mm256_add_epi32(total, _mm256_srli_epi32(n, 1));
    __m256i q = _mm256_cvttps_epi32(_mm256_div_ps(_mm256_cvtepi32_ps(x), _mm256_cvtepi32_ps(n)));
    const __m256i rem = _mm256_sub_epi32(x, _mm256_mullo_epi32(q, n));
    q = _mm256_add_epi32(q, _mm256_cmpgt_epi32(zero, rem));                      // rem < 0: one less
    q = _mm256_sub_epi32(q, _mm256_cmpgt_epi32(rem, _mm256_sub_epi32(n, one)));  // rem >= n: one more
    q = _mm256_andnot_si256(_mm256_cmpeq_epi32(c, zero), q);                     // invalid stays 0
    const __m128i q16 = _mm_packus_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + u), q16);
  }
  // The upper halves of the AVX registers are dirty: clear them before the SSE code runs,
  // which would otherwise pay a transition penalty on every instruction (the whole pipeline
  // after the filters ran at half speed).
  _mm256_zeroupper();
  divide_row(centre, out, u);  // the row's last pixels
}
#endif

void MeanFilter::divide_row(const std::uint16_t* centre, std::uint16_t* out, int u_begin) const {
  const std::uint64_t* recip = reciprocal_.data();
  for (int u = u_begin; u < width_; ++u) {
    const std::uint32_t c = centre[u];
    if (c == 0) continue;                                             // invalid stays invalid
    const std::uint32_t n = row_count_[static_cast<std::size_t>(u)];  // >= 1: the centre itself
    // The sum of the kept depths, n c + sum(d - c), is positive and below 2^24.
    const auto total =
        static_cast<std::uint32_t>(static_cast<std::int32_t>(n * c) + row_sum_[static_cast<std::size_t>(u)]);
    out[u] = static_cast<std::uint16_t>((static_cast<std::uint64_t>(total + n / 2) * recip[n]) >> 32);
  }
}

bool MeanFilter::apply(Frame& frame) {
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  if (frame.width != width_ || frame.height != height_ || frame.depth.size() != n) return false;
  const double edge_lsb = std::floor(p_.edge_mm / static_cast<double>(frame.depth_unit_mm));
  const int edge = edge_lsb >= 65535.0 ? 65535 : static_cast<int>(std::max(edge_lsb, 0.0));
  const int r = p_.radius, side = 2 * r + 1;
  const auto stride = static_cast<std::size_t>(stride_);
  const auto w = static_cast<std::size_t>(width_);
  // The padded copy (its borders stay 0), and whether a valid depth is within edge of 0
  // (then a neighbour of depth 0 could pass the edge test and is excluded explicitly).
  [[maybe_unused]] bool zero_can_pass = false;
  for (int v = 0; v < height_; ++v) {
    const std::uint16_t* src = frame.depth.data() + static_cast<std::size_t>(v) * w;
    std::memcpy(scratch_.data() + static_cast<std::size_t>(v + r) * stride + static_cast<std::size_t>(r), src,
                w * sizeof(std::uint16_t));
  }
  {
    const std::uint16_t* d = frame.depth.data();
    std::size_t i = 0;
#if defined(__SSE2__)
    // d in [1, edge]  <=>  (d - 1) mod 2^16 < edge  <=>  edge -sat (d - 1) != 0.
    const __m128i one = _mm_set1_epi16(1), edge_v = _mm_set1_epi16(static_cast<short>(std::min(edge, 65535)));
    __m128i any = _mm_setzero_si128();
    for (; i + 8 <= n; i += 8) {
      const __m128i x = _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(d + i)), one);
      any = _mm_or_si128(any, _mm_subs_epu16(edge_v, x));
    }
    zero_can_pass = _mm_movemask_epi8(_mm_cmpeq_epi16(any, _mm_setzero_si128())) != 0xffff;
#endif
    for (; i < n; ++i) zero_can_pass = zero_can_pass || (d[i] != 0 && d[i] <= edge);
  }
  [[maybe_unused]] const bool fits_16_bits = side * side * edge <= 32767;
  for (int v = 0; v < height_; ++v) {
    std::uint16_t* out = frame.depth.data() + static_cast<std::size_t>(v) * w;
#if defined(__x86_64__)
    if (fits_16_bits && use_avx2_) {
      if (r == 2)
        zero_can_pass ? row_avx2<true, 2>(v, edge, out) : row_avx2<false, 2>(v, edge, out);
      else
        zero_can_pass ? row_avx2<true, -1>(v, edge, out) : row_avx2<false, -1>(v, edge, out);
      continue;
    }
#endif
#if defined(__SSE2__)
    if (fits_16_bits && use_sse2_) {
      if (r == 2)  // the default 5x5, unrolled
        zero_can_pass ? row_sse2<true, 2>(v, edge, out) : row_sse2<false, 2>(v, edge, out);
      else
        zero_can_pass ? row_sse2<true, -1>(v, edge, out) : row_sse2<false, -1>(v, edge, out);
      continue;
    }
#endif
    row_plain(v, edge, out);
  }
  return true;
}

}  // namespace respgate
