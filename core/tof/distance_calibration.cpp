#include "core/tof/distance_calibration.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <iterator>
#include <numeric>
#include <stdexcept>

namespace respgate {

static_assert(std::endian::native == std::endian::little, "the calibration file format is written as little-endian");

namespace {

constexpr std::array<std::uint8_t, 8> kMagic{0x52, 0x47, 0x44, 0x43, 0x41, 0x4c, 0x0d, 0x0a};  // "RGDCAL\r\n"
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 32;
constexpr float kMaxAbsKappa_mm = 1000.0f;

int ceil_div(int a, int b) { return (a + b - 1) / b; }

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void put_f32(std::vector<std::uint8_t>& out, float f) { put_u32(out, std::bit_cast<std::uint32_t>(f)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

// The knot values v[0..n) (n >= 2), extended by one mirrored phantom knot at each end, so that
// the end segments have tangents too.
struct KnotsWithPhantomEnds {
  const float* v;
  int n;
  double operator()(int i) const {
    if (i < 0) return 2.0 * v[0] - static_cast<double>(v[1]);
    if (i >= n) return 2.0 * v[n - 1] - static_cast<double>(v[n - 2]);
    return v[i];
  }
};

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xffU] ^ (crc >> 8);
  return ~crc;
}

double kochanek_bartels(const float* x, const float* y, int n, double at, const KochanekBartels& tcb) {
  if (n <= 0) return 0.0;
  if (n == 1 || at <= static_cast<double>(x[0])) return y[0];
  if (at >= static_cast<double>(x[n - 1])) return y[n - 1];
  int k = 0;
  while (k + 2 < n && at >= static_cast<double>(x[k + 1])) ++k;
  const KnotsWithPhantomEnds X{x, n}, Y{y, n};
  const double t = tcb.tension, c = tcb.continuity, b = tcb.bias;
  const double n_prev = X(k) - X(k - 1), n_k = X(k + 1) - X(k), n_next = X(k + 2) - X(k + 1);
  const double y0 = Y(k), y1 = Y(k + 1);
  // Outgoing tangent at k and incoming tangent at k + 1 (per unit of the segment parameter),
  // with Kochanek & Bartels' correction for non-uniform knot spacing.
  double d_out = (1 - t) * (1 + b) * (1 - c) / 2 * (y0 - Y(k - 1)) + (1 - t) * (1 - b) * (1 + c) / 2 * (y1 - y0);
  double d_in = (1 - t) * (1 + b) * (1 + c) / 2 * (y1 - y0) + (1 - t) * (1 - b) * (1 - c) / 2 * (Y(k + 2) - y1);
  d_out *= 2.0 * n_k / (n_prev + n_k);
  d_in *= 2.0 * n_k / (n_k + n_next);
  const double s = (at - X(k)) / n_k;
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * d_out + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * d_in;
}

DistanceCalibration::DistanceCalibration(int width, int height, int block_size, int levels, int layers)
    : width_(width), height_(height), block_size_(block_size), levels_(levels), layers_(layers) {
  if (width < 1 || width > 4096 || height < 1 || height > 4096 || block_size < 1 || block_size > 256 || levels < 2 ||
      levels > 16 || layers < 1 || layers > 8)
    throw std::invalid_argument("DistanceCalibration: shape out of range");
  blocks_x_ = ceil_div(width, block_size);
  blocks_y_ = ceil_div(height, block_size);
  table_.assign(static_cast<std::size_t>(blocks_x_ * blocks_y_) * static_cast<std::size_t>(layers) * stride(), 0.0f);
  pixel_offset_mm_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);
  // A neutral, valid table: layers 1 m apart, knots 1000 apart, kappa 0.
  for (int b = 0; b < blocks_x_ * blocks_y_; ++b)
    for (int l = 0; l < layers; ++l) {
      layer_distance_mm(b, l) = 1000.0f * static_cast<float>(l + 1);
      for (int k = 0; k < levels; ++k) knot_amplitude(b, l)[k] = 1000.0f * static_cast<float>(k + 1);
    }
  prepare();
}

void DistanceCalibration::prepare() {
  const std::size_t stride = seg_stride();
  const int n = levels_;
  segments_.assign(static_cast<std::size_t>(blocks_x_ * blocks_y_) * static_cast<std::size_t>(layers_) * stride, 0.0);
  for (int b = 0; b < blocks_x_ * blocks_y_; ++b) {
    for (int l = 0; l < layers_; ++l) {
      double* out =
          segments_.data() +
          (static_cast<std::size_t>(b) * static_cast<std::size_t>(layers_) + static_cast<std::size_t>(l)) * stride;
      const float* x = &table_[slot(b, l) + 1];
      const float* y = x + n;
      const double d = table_[slot(b, l)];
      out[0] = d;
      out[1] = l + 1 < layers_ ? 1.0 / (static_cast<double>(table_[slot(b, l + 1)]) - d) : 0.0;
      out[2] = y[0];
      out[3] = y[n - 1];
      for (int k = 0; k < n; ++k) out[4 + k] = x[k];
      // The same Hermite form as kochanek_bartels() (T = C = B = 0, its phantom end knots),
      // per segment, expanded in t = a - x_k.
      const KnotsWithPhantomEnds X{x, n}, Y{y, n};
      for (int k = 0; k + 1 < n; ++k) {
        const double n_prev = X(k) - X(k - 1), n_k = X(k + 1) - X(k), n_next = X(k + 2) - X(k + 1);
        const double y0 = Y(k), y1 = Y(k + 1);
        const double d_out = (0.5 * (y0 - Y(k - 1)) + 0.5 * (y1 - y0)) * (2.0 * n_k / (n_prev + n_k));
        const double d_in = (0.5 * (y1 - y0) + 0.5 * (Y(k + 2) - y1)) * (2.0 * n_k / (n_k + n_next));
        // y(s) = y0 + s d_out + s^2 (3 (y1 - y0) - 2 d_out - d_in) + s^3 (2 (y0 - y1) + d_out + d_in), s = t / n_k.
        double* c = out + 4 + n + 4 * k;
        c[0] = y0;
        c[1] = d_out / n_k;
        c[2] = (3.0 * (y1 - y0) - 2.0 * d_out - d_in) / (n_k * n_k);
        c[3] = (2.0 * (y0 - y1) + d_out + d_in) / (n_k * n_k * n_k);
      }
    }
  }
  prepared_ = true;
}

double DistanceCalibration::block_kappa_mm(int block, double amplitude, double distance_mm) const {
  const auto layer_kappa = [&](int l) {
    return kochanek_bartels(knot_amplitude(block, l), knot_kappa_mm(block, l), levels_, amplitude);
  };
  if (layers_ == 1 || distance_mm <= static_cast<double>(layer_distance_mm(block, 0))) return layer_kappa(0);
  if (distance_mm >= static_cast<double>(layer_distance_mm(block, layers_ - 1))) return layer_kappa(layers_ - 1);
  int j = 0;
  while (j + 2 < layers_ && distance_mm >= static_cast<double>(layer_distance_mm(block, j + 1))) ++j;
  const double d0 = layer_distance_mm(block, j), d1 = layer_distance_mm(block, j + 1);
  const double w = (distance_mm - d0) / (d1 - d0);
  return (1.0 - w) * layer_kappa(j) + w * layer_kappa(j + 1);
}

double DistanceCalibration::kappa_mm(int u, int v, double amplitude, double distance_mm) const {
  const int block = (v / block_size_) * blocks_x_ + u / block_size_;
  return block_kappa_mm(block, amplitude, distance_mm) +
         static_cast<double>(pixel_offset_mm_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                                              static_cast<std::size_t>(u)]);
}

// kochanek_bartels() of one layer from its segments, without branches (amplitudes vary from
// pixel to pixel: a search that branches mispredicts). The amplitude is clamped to the knots
// (at the first knot segment 0 gives its value exactly, at the last one the last segment
// gives it within rounding); the segment k has x_k <= a < x_k+1, the last one up to x_n-1.
template <int kLevels>
inline double DistanceCalibration::prepared_layer_kappa(const double* layer, double amplitude) const {
  const double* x = layer + 4;
  const int n = kLevels > 0 ? kLevels : levels_;
  const double a = std::min(std::max(amplitude, x[0]), x[n - 1]);
  int k = 0;
#pragma GCC unroll 16
  for (int j = 1; j + 1 < n; ++j) k += a >= x[j] ? 1 : 0;
  const double* c = x + n + 4 * k;
  const double t = a - x[k];
  return c[0] + t * (c[1] + t * (c[2] + t * c[3]));
}

// Linear in distance between the layers around it, clamped to the first and last: also
// without branches (w = 0 at and below the first layer, 1 at and above the last).
template <int kLevels, int kLayers>
inline double DistanceCalibration::prepared_block_kappa(const double* block, double amplitude,
                                                        double distance_mm) const {
  const int layers = kLayers > 0 ? kLayers : layers_;
  if (layers == 1) return prepared_layer_kappa<kLevels>(block, amplitude);
  const std::size_t stride = kLevels > 0 ? static_cast<std::size_t>(4 + kLevels + 4 * (kLevels - 1)) : seg_stride();
  const double first = block[0], last = block[static_cast<std::size_t>(layers - 1) * stride];
  const double d = std::min(std::max(distance_mm, first), last);
  std::size_t j = 0;
#pragma GCC unroll 8
  for (int l = 1; l + 1 < layers; ++l) j += d >= block[static_cast<std::size_t>(l) * stride] ? 1 : 0;
  const double* lo = block + j * stride;
  const double w = (d - lo[0]) * lo[1];
  return (1.0 - w) * prepared_layer_kappa<kLevels>(lo, amplitude) +
         w * prepared_layer_kappa<kLevels>(lo + stride, amplitude);
}

double DistanceCalibration::prepared_kappa_mm(int u, int v, double amplitude, double distance_mm) const {
  if (!prepared_) return kappa_mm(u, v, amplitude, distance_mm);
  const auto block = static_cast<std::size_t>((v / block_size_) * blocks_x_ + u / block_size_);
  return prepared_block_kappa<0, 0>(segments_.data() + block * static_cast<std::size_t>(layers_) * seg_stride(),
                                    amplitude, distance_mm) +
         static_cast<double>(pixel_offset_mm_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                                              static_cast<std::size_t>(u)]);
}

bool DistanceCalibration::apply(Frame& frame) const {
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  if (frame.width != width_ || frame.height != height_ || frame.depth.size() != n || frame.amplitude.size() != n ||
      !(frame.depth_unit_mm > 0.0f))
    return false;
  if (!prepared_)
    apply_direct(frame);
  else if (levels_ == 8 && layers_ == 3)  // the builder's defaults (8 grey levels, 3 distances)
    apply_prepared<8, 3>(frame);
  else
    apply_prepared<0, 0>(frame);
  return true;
}

template <int kLevels, int kLayers>
void DistanceCalibration::apply_prepared(Frame& frame) const {
  const double unit = frame.depth_unit_mm;
  // x / unit as x * (1 / unit) where that is exact (unit a power of two, as the default 0.25).
  int exponent = 0;
  const bool power_of_two = std::frexp(unit, &exponent) == 0.5;
  const double inv_unit = 1.0 / unit;
  const std::size_t block_stride = static_cast<std::size_t>(layers_) * seg_stride();
  const auto w = static_cast<std::size_t>(width_);
  std::uint16_t* depth = frame.depth.data();
  const std::uint16_t* amplitude = frame.amplitude.data();
  const float* offset = pixel_offset_mm_.data();
  for (int v = 0; v < height_; ++v) {
    const double* blocks = segments_.data() + static_cast<std::size_t>((v / block_size_) * blocks_x_) * block_stride;
    const std::size_t row = static_cast<std::size_t>(v) * w;
    // Block by block along the row.
    for (int u0 = 0; u0 < width_; u0 += block_size_, blocks += block_stride) {
      const std::size_t end = row + static_cast<std::size_t>(std::min(u0 + block_size_, width_));
      for (std::size_t i = row + static_cast<std::size_t>(u0); i < end; ++i) {
        const std::uint16_t q = depth[i];
        if (q == 0) continue;
        const double d = static_cast<double>(q) * unit;
        const double kappa = prepared_block_kappa<kLevels, kLayers>(blocks, static_cast<double>(amplitude[i]), d) +
                             static_cast<double>(offset[i]);
        const double corrected = (power_of_two ? (d - kappa) * inv_unit : (d - kappa) / unit) + 0.5;
        depth[i] = corrected >= 1.0 && corrected < 65535.0 ? static_cast<std::uint16_t>(corrected) : std::uint16_t{0};
      }
    }
  }
}

void DistanceCalibration::apply_direct(Frame& frame) const {
  const double unit = frame.depth_unit_mm;
  std::size_t i = 0;
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u, ++i) {
      const std::uint16_t q = frame.depth[i];
      if (q == 0) continue;
      const double d = static_cast<double>(q) * unit;
      const double corrected = (d - kappa_mm(u, v, static_cast<double>(frame.amplitude[i]), d)) / unit + 0.5;
      frame.depth[i] =
          corrected >= 1.0 && corrected < 65535.0 ? static_cast<std::uint16_t>(corrected) : std::uint16_t{0};
    }
  }
}

std::vector<std::uint8_t> DistanceCalibration::to_bytes() const {
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderBytes + 4 * (table_.size() + pixel_offset_mm_.size()) + 4);
  for (const std::uint8_t m : kMagic) out.push_back(m);
  put_u32(out, kVersion);
  put_u32(out, static_cast<std::uint32_t>(width_));
  put_u32(out, static_cast<std::uint32_t>(height_));
  put_u32(out, static_cast<std::uint32_t>(block_size_));
  put_u32(out, static_cast<std::uint32_t>(levels_));
  put_u32(out, static_cast<std::uint32_t>(layers_));
  for (const float f : table_) put_f32(out, f);
  for (const float f : pixel_offset_mm_) put_f32(out, f);
  put_u32(out, crc32(out.data(), out.size()));
  return out;
}

std::string DistanceCalibration::check() const {
  for (int b = 0; b < blocks_x_ * blocks_y_; ++b) {
    const std::string where = "block " + std::to_string(b);
    for (int l = 0; l < layers_; ++l) {
      const float d = layer_distance_mm(b, l);
      if (!std::isfinite(d) || d <= 0.0f)
        return where + ": distance layer " + std::to_string(l) + " is not a positive number";
      if (l > 0 && !(d > layer_distance_mm(b, l - 1))) return where + ": distance layers are not strictly increasing";
      const float* a = knot_amplitude(b, l);
      const float* k = knot_kappa_mm(b, l);
      for (int j = 0; j < levels_; ++j) {
        if (!std::isfinite(a[j]) || !std::isfinite(k[j])) return where + ": a knot is not a finite number";
        if (std::abs(k[j]) > kMaxAbsKappa_mm) return where + ": a kappa exceeds 1000 mm";
        if (j > 0 && !(a[j] > a[j - 1])) return where + ": knot amplitudes are not strictly increasing";
      }
    }
  }
  for (const float o : pixel_offset_mm_)
    if (!std::isfinite(o) || std::abs(o) > kMaxAbsKappa_mm) return "a pixel offset is not finite or exceeds 1000 mm";
  return {};
}

std::optional<DistanceCalibration> DistanceCalibration::from_bytes(const std::vector<std::uint8_t>& bytes,
                                                                   std::string& error) {
  if (bytes.size() < kHeaderBytes + 4) {
    error = "too short for a distance calibration (" + std::to_string(bytes.size()) + " bytes)";
    return std::nullopt;
  }
  if (!std::equal(kMagic.begin(), kMagic.end(), bytes.begin())) {
    error = "not a respgate distance calibration file (bad magic)";
    return std::nullopt;
  }
  const std::uint8_t* p = bytes.data();
  const std::uint32_t version = get_u32(p + 8);
  if (version != kVersion) {
    error = "unsupported calibration format version " + std::to_string(version) + " (this build reads version 1)";
    return std::nullopt;
  }
  const std::uint32_t w = get_u32(p + 12), h = get_u32(p + 16), bs = get_u32(p + 20), levels = get_u32(p + 24),
                      layers = get_u32(p + 28);
  if (w < 1 || w > 4096 || h < 1 || h > 4096 || bs < 1 || bs > 256 || levels < 2 || levels > 16 || layers < 1 ||
      layers > 8) {
    error = "dimensions out of range (width " + std::to_string(w) + ", height " + std::to_string(h) + ", block " +
            std::to_string(bs) + ", levels " + std::to_string(levels) + ", layers " + std::to_string(layers) + ")";
    return std::nullopt;
  }
  DistanceCalibration cal(static_cast<int>(w), static_cast<int>(h), static_cast<int>(bs), static_cast<int>(levels),
                          static_cast<int>(layers));
  const std::size_t expected = kHeaderBytes + 4 * (cal.table_.size() + cal.pixel_offset_mm_.size()) + 4;
  if (bytes.size() != expected) {
    error = "file length " + std::to_string(bytes.size()) + " bytes does not match its header (expected " +
            std::to_string(expected) + ")";
    return std::nullopt;
  }
  const std::uint32_t stored_crc = get_u32(p + expected - 4);
  if (crc32(p, expected - 4) != stored_crc) {
    error = "CRC-32 mismatch: the file is corrupt";
    return std::nullopt;
  }
  std::size_t at = kHeaderBytes;
  for (float& f : cal.table_) f = std::bit_cast<float>(get_u32(p + at)), at += 4;
  for (float& f : cal.pixel_offset_mm_) f = std::bit_cast<float>(get_u32(p + at)), at += 4;
  if (std::string why = cal.check(); !why.empty()) {
    error = "invalid table: " + why;
    return std::nullopt;
  }
  cal.prepare();
  return cal;
}

// ---------------------------------------------------------------------------------------------

CalibrationBuilder::CalibrationBuilder(const CameraIntrinsics& intrinsics, const CalibrationBuildParams& params)
    : params_(params), rays_(intrinsics) {
  if (params.block_size < 1 || params.block_size > 256 || params.levels < 2 || params.levels > 16)
    throw std::invalid_argument("CalibrationBuilder: block_size or levels out of range");
}

void CalibrationBuilder::begin_board(double distance_mm, const std::vector<std::int8_t>& level_per_pixel) {
  const std::size_t n = static_cast<std::size_t>(rays_.width()) * static_cast<std::size_t>(rays_.height());
  if (open_) throw std::invalid_argument("CalibrationBuilder: a board is already open");
  if (level_per_pixel.size() != n) throw std::invalid_argument("CalibrationBuilder: level map of the wrong size");
  if (!(distance_mm > 100.0 && distance_mm < 20000.0))
    throw std::invalid_argument("CalibrationBuilder: board distance out of range");
  for (const std::int8_t l : level_per_pixel)
    if (l < -1 || l >= params_.levels) throw std::invalid_argument("CalibrationBuilder: grey level out of range");
  Board b;
  b.distance_mm = distance_mm;
  b.level = level_per_pixel;
  boards_.push_back(std::move(b));
  sum_d_.assign(n, 0.0);
  sum_a_.assign(n, 0.0);
  count_.assign(n, 0);
  open_ = true;
  open_frames_ = 0;
}

bool CalibrationBuilder::add_frame(const Frame& frame) {
  if (!open_ || frame.width != rays_.width() || frame.height != rays_.height() || frame.depth.size() != sum_d_.size() ||
      frame.amplitude.size() != sum_d_.size())
    return false;
  const double unit = frame.depth_unit_mm;
  for (std::size_t i = 0; i < sum_d_.size(); ++i) {
    if (frame.depth[i] == 0) continue;
    sum_d_[i] += static_cast<double>(frame.depth[i]) * unit;
    sum_a_[i] += frame.amplitude[i];
    ++count_[i];
  }
  ++open_frames_;
  return true;
}

void CalibrationBuilder::end_board() {
  if (!open_) return;
  Board& b = boards_.back();
  const std::size_t n = sum_d_.size();
  b.error_mm.assign(n, std::nanf(""));
  b.amplitude.assign(n, 0.0f);
  b.true_mm.assign(n, 0.0f);
  const double need = params_.min_valid_share * open_frames_;
  for (std::size_t i = 0; i < n; ++i) {
    const double truth = b.distance_mm / static_cast<double>(rays_.ray(i).z());
    b.true_mm[i] = static_cast<float>(truth);
    if (count_[i] == 0 || static_cast<double>(count_[i]) < need || b.level[i] < 0) continue;
    const double c = count_[i];
    b.error_mm[i] = static_cast<float>(sum_d_[i] / c - truth);
    b.amplitude[i] = static_cast<float>(sum_a_[i] / c);
  }
  open_ = false;
}

std::vector<double> CalibrationBuilder::layer_distances(std::string& error) const {
  std::vector<double> layer_d;
  for (const Board& b : boards_)
    if (std::none_of(layer_d.begin(), layer_d.end(), [&](double d) { return std::abs(d - b.distance_mm) <= 1.0; }))
      layer_d.push_back(b.distance_mm);
  std::sort(layer_d.begin(), layer_d.end());
  if (layer_d.size() > 8) {
    error = "more than 8 board distances";
    return {};
  }
  return layer_d;
}

bool CalibrationBuilder::fill_block_layer(DistanceCalibration& cal, int bx, int by, int layer,
                                          const std::vector<double>& layer_d, std::string& error) const {
  const int w = rays_.width(), h = rays_.height(), bs = params_.block_size, levels = params_.levels;
  const int layers = static_cast<int>(layer_d.size());
  const int block = by * cal.blocks_x() + bx;
  const auto layer_of = [&](const Board& b) {
    for (int l = 0; l < layers; ++l)
      if (std::abs(layer_d[static_cast<std::size_t>(l)] - b.distance_mm) <= 1.0) return l;
    return 0;
  };
  struct Acc {
    double amp = 0, err = 0;
    int count = 0;
  };
  std::vector<Acc> acc(static_cast<std::size_t>(levels));
  double sum_true = 0.0;
  int n_true = 0;
  for (const Board& b : boards_) {
    if (layer_of(b) != layer) continue;
    for (int v = by * bs; v < std::min(h, (by + 1) * bs); ++v)
      for (int u = bx * bs; u < std::min(w, (bx + 1) * bs); ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
        if (!std::isfinite(b.error_mm[i])) continue;
        Acc& a = acc[static_cast<std::size_t>(b.level[i])];
        a.amp += b.amplitude[i];
        a.err += b.error_mm[i];
        ++a.count;
        sum_true += b.true_mm[i];
        ++n_true;
      }
  }
  std::vector<std::pair<float, float>> knots;
  for (int k = 0; k < levels; ++k) {
    const Acc& a = acc[static_cast<std::size_t>(k)];
    if (a.count < params_.min_pixels_per_knot) {
      error = "block (" + std::to_string(bx) + ", " + std::to_string(by) + ") at " +
              std::to_string(static_cast<int>(std::lround(layer_d[static_cast<std::size_t>(layer)]))) +
              " mm: grey level " + std::to_string(k) + " has " + std::to_string(a.count) + " usable pixels (need " +
              std::to_string(params_.min_pixels_per_knot) + ")";
      return false;
    }
    knots.emplace_back(static_cast<float>(a.amp / a.count), static_cast<float>(a.err / a.count));
  }
  std::sort(knots.begin(), knots.end());
  for (int k = 0; k < levels; ++k) {
    const auto& [amp, kappa] = knots[static_cast<std::size_t>(k)];
    if (k > 0 && !(amp > knots[static_cast<std::size_t>(k - 1)].first)) {
      error = "block (" + std::to_string(bx) + ", " + std::to_string(by) + "): two grey levels have the same amplitude";
      return false;
    }
    cal.knot_amplitude(block, layer)[k] = amp;
    cal.knot_kappa_mm(block, layer)[k] = kappa;
  }
  cal.layer_distance_mm(block, layer) = static_cast<float>(sum_true / n_true);
  return true;
}

void CalibrationBuilder::fill_pixel_offsets(DistanceCalibration& cal) const {
  // Weighted by amplitude^2: the inverse of the noise variance, which falls as 1/a.
  const int w = rays_.width(), h = rays_.height(), bs = params_.block_size;
  std::vector<double> sum_w(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0), sum_wr(sum_w.size(), 0.0);
  for (const Board& b : boards_)
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
        if (!std::isfinite(b.error_mm[i])) continue;
        const int block = (v / bs) * cal.blocks_x() + u / bs;
        const double measured = static_cast<double>(b.true_mm[i]) + static_cast<double>(b.error_mm[i]);
        const double r = static_cast<double>(b.error_mm[i]) - cal.block_kappa_mm(block, b.amplitude[i], measured);
        const double wt = static_cast<double>(b.amplitude[i]) * static_cast<double>(b.amplitude[i]);
        sum_w[i] += wt;
        sum_wr[i] += wt * r;
      }
  for (std::size_t i = 0; i < sum_w.size(); ++i)
    cal.pixel_offset_mm()[i] = sum_w[i] > 0.0 ? static_cast<float>(sum_wr[i] / sum_w[i]) : 0.0f;
}

std::optional<DistanceCalibration> CalibrationBuilder::build(std::string& error) const {
  if (boards_.empty() || open_) {
    error = boards_.empty() ? "no board captured" : "a board is still open";
    return std::nullopt;
  }
  const std::vector<double> layer_d = layer_distances(error);
  if (layer_d.empty()) return std::nullopt;
  const int layers = static_cast<int>(layer_d.size());
  DistanceCalibration cal(rays_.width(), rays_.height(), params_.block_size, params_.levels, layers);
  for (int by = 0; by < cal.blocks_y(); ++by)
    for (int bx = 0; bx < cal.blocks_x(); ++bx)
      for (int l = 0; l < layers; ++l)
        if (!fill_block_layer(cal, bx, by, l, layer_d, error)) return std::nullopt;
  fill_pixel_offsets(cal);
  if (std::string why = cal.check(); !why.empty()) {
    error = "built table is invalid: " + why;
    return std::nullopt;
  }
  cal.prepare();
  return cal;
}

std::vector<std::int8_t> striped_board_levels(const CameraIntrinsics& camera, const StripedBoard& board, int levels) {
  if (!(board.stripe_width_mm > 0.0) || levels < 1 || levels > 127)
    throw std::invalid_argument("striped_board_levels: stripe width and levels must be positive");
  const RayTable rays(camera);
  const std::size_t n = static_cast<std::size_t>(rays.width()) * static_cast<std::size_t>(rays.height());
  std::vector<std::int8_t> level(n);
  const double period = levels;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d r = rays.ray(i).cast<double>();
    const double t = board.distance_mm / r.z();  // along the ray to the plane
    const double stripe = std::floor(r.x() * t / board.stripe_width_mm + board.shift_stripes);
    level[i] = static_cast<std::int8_t>(stripe - period * std::floor(stripe / period));
  }
  return level;
}

}  // namespace respgate
