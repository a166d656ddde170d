#include "core/filters/temporal_variance.hpp"

#include <algorithm>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace respgate {

TemporalVarianceFilter::TemporalVarianceFilter(const TemporalVarianceParams& params, int width, int height,
                                               VarianceVectors vectors)
    : p_(params),
      width_(width),
      height_(height),
      n_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
  p_.frames = std::clamp(p_.frames, 2, TemporalVarianceParams::kMaxFrames);
  p_.min_samples = std::clamp(p_.min_samples, 2, p_.frames);
  ring_.resize(static_cast<std::size_t>(p_.frames) * n_);
  sum_.resize(n_);
  sum2_.resize(n_);
  count_.resize(n_);
#if defined(__x86_64__)
  use_avx2_ = vectors == VarianceVectors::kWidest && __builtin_cpu_supports("avx2");
#else
  static_cast<void>(vectors);
#endif
}

void TemporalVarianceFilter::reset() {
  std::fill(ring_.begin(), ring_.end(), std::uint16_t{0});
  std::fill(sum_.begin(), sum_.end(), 0U);
  std::fill(sum2_.begin(), sum2_.end(), std::uint64_t{0});
  std::fill(count_.begin(), count_.end(), std::uint8_t{0});
  head_ = 0;
}

bool TemporalVarianceFilter::apply(Frame& frame) {
  if (frame.width != width_ || frame.height != height_ || frame.depth.size() != n_ || frame.amplitude.size() != n_)
    return false;
  const double unit = static_cast<double>(frame.depth_unit_mm);
  // Compare count * (count * sum2 - sum^2) = count^2 (count - 1) * var ... in LSB^2, as doubles
  // from exact integers. kRelative: var * a^2 > relative * (sigma_ref * a_ref / unit)^2.
  const double k_sigma = p_.noise.sigma_mm_at_ref * p_.noise.ref_amplitude / unit;
  Thresholds t;
  t.rel_k = p_.relative_threshold * k_sigma * k_sigma;
  t.abs_lsb2 = p_.absolute_threshold_mm2 / (unit * unit);
  t.relative = p_.mode == VarianceThreshold::kRelative;
  t.min_samples = static_cast<std::uint32_t>(p_.min_samples);
  std::uint16_t* plane = ring_.data() + static_cast<std::size_t>(head_) * n_;
  std::uint16_t* depth = frame.depth.data();
  const std::uint16_t* amp = frame.amplitude.data();
  std::size_t done = 0, removed = 0;
#if defined(__x86_64__)
  if (use_avx2_) {
    done = n_ / 4 * 4;
    removed = update_avx2(done, t, plane, depth, amp);
  }
#endif
  removed += update_plain(done, n_, t, plane, depth, amp);
  head_ = head_ + 1 == p_.frames ? 0 : head_ + 1;
  last_removed_ = removed;
  return true;
}

std::size_t TemporalVarianceFilter::update_plain(std::size_t from, std::size_t to, const Thresholds& t,
                                                 std::uint16_t* plane, std::uint16_t* depth, const std::uint16_t* amp) {
  // Raw pointers: the count is stored as u8, which may alias anything, so through the
  // vectors every iteration would reload their data pointers.
  std::uint32_t* const sum = sum_.data();
  std::uint64_t* const sum2 = sum2_.data();
  std::uint8_t* const count = count_.data();
  std::size_t removed = 0;
  for (std::size_t i = from; i < to; ++i) {
    const std::uint32_t old = plane[i];
    std::uint32_t s = sum[i];
    std::uint64_t s2 = sum2[i];
    std::uint32_t c = count[i];
    if (old != 0) s -= old, s2 -= static_cast<std::uint64_t>(old) * old, --c;
    const std::uint32_t d = depth[i];
    plane[i] = static_cast<std::uint16_t>(d);
    if (d != 0) {
      s += d, s2 += static_cast<std::uint64_t>(d) * d, ++c;
      if (c >= t.min_samples) {
        // Unbiased variance (LSB^2) = (c * s2 - s^2) / (c (c - 1)); the numerator is exact.
        const auto num = static_cast<double>(static_cast<std::uint64_t>(c) * s2 - static_cast<std::uint64_t>(s) * s);
        const double var = num / static_cast<double>(c * (c - 1));
        const double a = std::max(static_cast<double>(amp[i]), 1.0);
        if (t.relative ? var * a * a > t.rel_k : var > t.abs_lsb2) {
          depth[i] = 0;
          ++removed;
        }
      }
    }
    sum[i] = s;
    sum2[i] = s2;
    count[i] = static_cast<std::uint8_t>(c);
  }
  return removed;
}

#if defined(__x86_64__)
namespace {

// Exact conversion of 64-bit integers below 2^52 to double: the integer is the mantissa of
// 2^52 + x, from which 2^52 is taken away.
__attribute__((target("avx2"))) inline __m256d small_u64_to_double(__m256i x) {
  const __m256i magic_bits = _mm256_set1_epi64x(0x4330000000000000LL);
  const __m256d magic = _mm256_castsi256_pd(magic_bits);
  return _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(x, magic_bits)), magic);
}

}  // namespace

// update_plain for 4 pixels at a time, without branches, in 64-bit lanes. Every quantity is
// below 2^52 (kMaxFrames = 64 samples of 16 bits: the sum below 2^22, the sum of squares
// below 2^38, count * sum2 below 2^44), so the integer products are exact and convert to double
// exactly; the division and the products are the same IEEE operations as in update_plain.
__attribute__((target("avx2"))) std::size_t TemporalVarianceFilter::update_avx2(std::size_t to, const Thresholds& t,
                                                                                std::uint16_t* plane,
                                                                                std::uint16_t* depth,
                                                                                const std::uint16_t* amp) {
  static_assert(TemporalVarianceParams::kMaxFrames <= 64, "the lanes' bounds assume at most 64 samples");
  std::uint32_t* const sum = sum_.data();
  std::uint64_t* const sum2 = sum2_.data();
  std::uint8_t* const count = count_.data();
  const __m256i zero = _mm256_setzero_si256();
  const __m256i one = _mm256_set1_epi64x(1);
  const __m256i min_minus_one = _mm256_set1_epi64x(static_cast<long long>(t.min_samples) - 1);
  const __m256d threshold = _mm256_set1_pd(t.relative ? t.rel_k : t.abs_lsb2);
  const __m256d one_pd = _mm256_set1_pd(1.0);
  std::size_t removed = 0;
  alignas(32) std::uint64_t s_out[4], c_out[4];
  for (std::size_t i = 0; i < to; i += 4) {
    const __m256i old = _mm256_cvtepu16_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(plane + i)));
    const __m128i d16 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(depth + i));
    const __m256i d = _mm256_cvtepu16_epi64(d16);
    const __m256i s_in = _mm256_cvtepu32_epi64(_mm_loadu_si128(reinterpret_cast<const __m128i*>(sum + i)));
    const __m256i s2_in = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(sum2 + i));
    std::uint32_t c4;
    __builtin_memcpy(&c4, count + i, sizeof c4);
    const __m256i c_in = _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(static_cast<int>(c4)));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(plane + i), d16);
    // A sample of 0 (invalid) adds nothing to the sums and is not counted.
    const __m256i old_valid = _mm256_andnot_si256(_mm256_cmpeq_epi64(old, zero), one);
    const __m256i d_valid_mask = _mm256_xor_si256(_mm256_cmpeq_epi64(d, zero), _mm256_set1_epi64x(-1));
    const __m256i s = _mm256_add_epi64(_mm256_sub_epi64(s_in, old), d);
    const __m256i s2 = _mm256_add_epi64(_mm256_sub_epi64(s2_in, _mm256_mul_epu32(old, old)), _mm256_mul_epu32(d, d));
    const __m256i c = _mm256_add_epi64(_mm256_sub_epi64(c_in, old_valid), _mm256_and_si256(d_valid_mask, one));
    // c * s2 (s2 up to 2^38: its two 32-bit halves), s^2 (s below 2^32), c (c - 1).
    const __m256i c_s2 = _mm256_add_epi64(_mm256_mul_epu32(c, s2),
                                          _mm256_slli_epi64(_mm256_mul_epu32(c, _mm256_srli_epi64(s2, 32)), 32));
    const __m256i num = _mm256_sub_epi64(c_s2, _mm256_mul_epu32(s, s));
    const __m256i pairs = _mm256_mul_epu32(c, _mm256_sub_epi64(c, one));
    const __m256d var = _mm256_div_pd(small_u64_to_double(num), small_u64_to_double(pairs));
    const __m128i amp16 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(amp + i));
    const __m256d a = _mm256_max_pd(_mm256_cvtepi32_pd(_mm_cvtepu16_epi32(amp16)), one_pd);
    const __m256d tested = t.relative ? _mm256_mul_pd(_mm256_mul_pd(var, a), a) : var;
    const __m256i above = _mm256_castpd_si256(_mm256_cmp_pd(tested, threshold, _CMP_GT_OQ));
    const __m256i enough = _mm256_cmpgt_epi64(c, min_minus_one);
    const __m256i remove = _mm256_and_si256(_mm256_and_si256(above, enough), d_valid_mask);
    const int remove_bits = _mm256_movemask_pd(_mm256_castsi256_pd(remove));
    if (remove_bits != 0) {
      for (int k = 0; k < 4; ++k)
        if ((remove_bits >> k) & 1) depth[i + static_cast<std::size_t>(k)] = 0;
      removed += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(remove_bits)));
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(sum2 + i), s2);
    _mm256_store_si256(reinterpret_cast<__m256i*>(s_out), s);
    _mm256_store_si256(reinterpret_cast<__m256i*>(c_out), c);
    for (int k = 0; k < 4; ++k) {
      sum[i + static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(s_out[k]);
      count[i + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(c_out[k]);
    }
  }
  // The upper halves of the AVX registers cleared for the SSE code after this (see
  // MeanFilter::divide_row_avx2): the compiler does not always do it for a target("avx2")
  // function (not in the sanitizer build).
  _mm256_zeroupper();
  return removed;
}
#endif

}  // namespace respgate
