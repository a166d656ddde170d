#pragma once
// Distance calibration: removes the systematic, intensity-, distance- and pixel-dependent
// error of the ToF distance (DESIGN.md, "Distance calibration").
//
// Model. The measured radial distance d_meas of pixel p at amplitude a is
//     d_meas = d_true + kappa(p, a, d),   kappa(p, a, d) = K_block(p)(a, d) + o(p)
// and apply() subtracts kappa. K is a lookup table per PIXEL BLOCK (block_size x block_size
// pixels, default 10x10), per DISTANCE LAYER (one per board distance of the captures, e.g.
// 1.0, 1.2, 1.4 m) and per INTENSITY KNOT (one per grey level of the boards, 8): each knot
// holds the block's mean amplitude of that grey level at that distance and its mean offset.
// o(p) is a per-pixel offset (the residual fixed pattern inside a block, averaged over all
// captures). Why blocks: a per-pixel table of 8 levels x 3 distances would be 24 averages of
// single pixels, each as noisy as that pixel at that grey level (the dark levels at 1.4 m are
// several mm even after 60 frames), and per pixel only one grey level is seen per board
// position; the intensity curve is smooth across the sensor, so it is estimated per block
// from ~100 pixels per knot, and only what does not depend on intensity is kept per pixel.
//
// Interpolation of K_block(a, d):
//   - between intensities: Kochanek-Bartels spline with tension = continuity = bias = 0
//     (Catmull-Rom) through the knots (a_k, kappa_k), k = 0..levels-1, sorted by a, with the
//     non-uniform knot spacing correction of Kochanek & Bartels (1984) so the curve is C1 in
//     a. The phantom neighbours of the end knots are their linear extrapolations (so the end
//     segments are not flattened) and the curve is CLAMPED outside [a_0, a_last]: it returns
//     the end knot's value there.
//   - between distances: linear in the measured radial distance between the block's layers
//     (each layer's distance is the block's mean true radial distance to that board), clamped
//     to the nearest layer outside their range.
//
// Speed: prepare() turns every block's layers into cubic polynomials per spline
// segment (coefficients in a - a_k, from the same Hermite form as kochanek_bartels()) and
// the reciprocals of the layer spacings, once; apply() then finds the segment and evaluates
// a polynomial per layer, walking the image block by block (no division per pixel to find
// the block). Same result as the direct evaluation within float rounding (tests/core/
// test_tof.cpp: kappa within 1e-3 mm on random tables; in practice ~1e-12 mm).
// from_bytes() and CalibrationBuilder::build() prepare; the non-const table accessors mark
// the table changed, and apply() of a changed, unprepared table evaluates the splines
// directly (right, only slower). Call prepare() after filling a table by hand.
//
// File format (little-endian, all sizes checked on load):
//   offset  size  field
//        0     8  magic "RGDCAL\r\n"  (0x52 0x47 0x44 0x43 0x41 0x4c 0x0d 0x0a)
//        8     4  u32 version = 1
//       12     4  u32 width, u32 height (1..4096)
//       20     4  u32 block_size (1..256); blocks_x = ceil(width / block_size), same for y
//       24     4  u32 levels (intensity knots, 2..16)
//       28     4  u32 layers (distance layers, 1..8)
//       32     .  f32 table, per block (row-major), per layer: distance_mm,
//                 amplitude[levels], kappa_mm[levels]     ((1 + 2 levels) floats)
//        .     .  f32 pixel_offset_mm[width * height] (row-major)
//        .     4  u32 CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of every byte before it
// Load checks: size, magic, version, dimensions, exact file length, CRC, every value finite,
// |kappa| and |offset| <= 1000 mm, amplitudes strictly increasing within a layer, distances
// strictly increasing and positive within a block. Failures are reported as text, never thrown.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/camera/camera_model.hpp"
#include "core/camera/frame.hpp"
#include "core/camera/ray_table.hpp"

namespace respgate {

// Kochanek-Bartels spline through n >= 2 knots (x strictly increasing), evaluated at `at`;
// clamped (end values) outside [x_0, x_{n-1}]. No allocation.
struct KochanekBartels {
  double tension = 0.0, continuity = 0.0, bias = 0.0;
};
[[nodiscard]] double kochanek_bartels(const float* x, const float* y, int n, double at,
                                      const KochanekBartels& tcb = {});

// CRC-32 (IEEE, reflected polynomial 0xEDB88320, initial and final xor 0xFFFFFFFF).
[[nodiscard]] std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

class DistanceCalibration {
 public:
  // An empty table of the given shape (kappa 0 everywhere); the builder fills it.
  DistanceCalibration(int width, int height, int block_size, int levels, int layers);

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] int block_size() const { return block_size_; }
  [[nodiscard]] int blocks_x() const { return blocks_x_; }
  [[nodiscard]] int blocks_y() const { return blocks_y_; }
  [[nodiscard]] int levels() const { return levels_; }
  [[nodiscard]] int layers() const { return layers_; }

  // Table access. block = by * blocks_x + bx. The non-const ones mark the table changed
  // (apply() evaluates directly until prepare() is called again).
  [[nodiscard]] float& layer_distance_mm(int block, int layer) {
    prepared_ = false;
    return table_[slot(block, layer)];
  }
  [[nodiscard]] float* knot_amplitude(int block, int layer) {
    prepared_ = false;
    return &table_[slot(block, layer) + 1];
  }
  [[nodiscard]] float* knot_kappa_mm(int block, int layer) {
    prepared_ = false;
    return &table_[slot(block, layer) + 1 + static_cast<std::size_t>(levels_)];
  }
  [[nodiscard]] const float* knot_amplitude(int block, int layer) const { return &table_[slot(block, layer) + 1]; }
  [[nodiscard]] const float* knot_kappa_mm(int block, int layer) const {
    return &table_[slot(block, layer) + 1 + static_cast<std::size_t>(levels_)];
  }
  [[nodiscard]] float layer_distance_mm(int block, int layer) const { return table_[slot(block, layer)]; }
  [[nodiscard]] std::vector<float>& pixel_offset_mm() { return pixel_offset_mm_; }
  [[nodiscard]] const std::vector<float>& pixel_offset_mm() const { return pixel_offset_mm_; }

  // The block table alone, K_block(a, d) (without the pixel offset).
  [[nodiscard]] double block_kappa_mm(int block, double amplitude, double distance_mm) const;
  // kappa of pixel (u, v) at this amplitude and measured radial distance (the direct
  // evaluation: kochanek_bartels() per layer).
  [[nodiscard]] double kappa_mm(int u, int v, double amplitude, double distance_mm) const;

  // Precomputes the spline segments for apply() (allocates; not on the real-time path).
  void prepare();
  // Whether the precomputed segments match the table (prepare() since the last change).
  [[nodiscard]] bool prepared() const { return prepared_; }
  // kappa of pixel (u, v) as apply() computes it: from the precomputed segments when
  // prepared(), else kappa_mm().
  [[nodiscard]] double prepared_kappa_mm(int u, int v, double amplitude, double distance_mm) const;

  // Corrects frame.depth in place: d <- d - kappa(p, amplitude, d) for every valid pixel
  // (depth != 0); a corrected distance that falls outside (0, 65535) LSB becomes invalid.
  // Allocation-free. Returns false, leaving the frame untouched, if its size differs.
  bool apply(Frame& frame) const;

  // Serialisation (format above). from_bytes/load return nullopt and set error on failure.
  [[nodiscard]] std::vector<std::uint8_t> to_bytes() const;
  [[nodiscard]] static std::optional<DistanceCalibration> from_bytes(const std::vector<std::uint8_t>& bytes,
                                                                     std::string& error);
  [[nodiscard]] bool save(const std::string& path, std::string& error) const;
  [[nodiscard]] static std::optional<DistanceCalibration> load(const std::string& path, std::string& error);

  // Checks the invariants of a table (as from_bytes does); empty string when fine.
  [[nodiscard]] std::string check() const;

 private:
  [[nodiscard]] std::size_t stride() const { return 1 + 2 * static_cast<std::size_t>(levels_); }
  [[nodiscard]] std::size_t slot(int block, int layer) const {
    return (static_cast<std::size_t>(block) * static_cast<std::size_t>(layers_) + static_cast<std::size_t>(layer)) *
           stride();
  }
  // The precomputed form of one block's layer l, at segments_[(block * layers + l) * seg_stride()]:
  //   [0] distance_mm, [1] 1 / (distance of layer l + 1 - distance_mm) (0 for the last layer),
  //   [2] kappa below the first knot, [3] kappa above the last knot, [4 .. 4 + levels) knot
  //   amplitudes, then per segment k = 0 .. levels - 2: c0, c1, c2, c3 with
  //   kappa(a) = c0 + t (c1 + t (c2 + t c3)), t = a - a_k.
  [[nodiscard]] std::size_t seg_stride() const {
    return 4 + static_cast<std::size_t>(levels_) + 4 * static_cast<std::size_t>(levels_ - 1);
  }
  // kLevels, kLayers > 0: known at compile time (the loops unrolled), else levels_, layers_.
  template <int kLevels>
  [[nodiscard]] double prepared_layer_kappa(const double* layer, double amplitude) const;
  template <int kLevels, int kLayers>
  [[nodiscard]] double prepared_block_kappa(const double* block, double amplitude, double distance_mm) const;
  template <int kLevels, int kLayers>
  void apply_prepared(Frame& frame) const;
  void apply_direct(Frame& frame) const;

  int width_, height_, block_size_, blocks_x_, blocks_y_, levels_, layers_;
  std::vector<float> table_;
  std::vector<float> pixel_offset_mm_;
  std::vector<double> segments_;
  bool prepared_ = false;
};

struct CalibrationBuildParams {
  int block_size = 10;
  int levels = 8;
  // A pixel's mean over a board is used only if it was valid in at least this share of the
  // board's frames (a pixel valid only in its lucky frames would be biased).
  double min_valid_share = 0.8;
  // A knot needs at least this many pixels of its grey level in its block.
  int min_pixels_per_knot = 4;
};

// Builds a DistanceCalibration from board captures. A board is a plane perpendicular to the
// optical axis at distance D (along the axis, mm) carrying grey levels 0..levels-1; the true
// radial distance of pixel p is D / ray(p).z (camera coordinates of the ray table). For each
// board: begin_board(D, grey level per pixel, -1 = do not use), add_frame() many frames,
// end_board(). Boards at the same D (within 1 mm) form one distance layer; to give every
// pixel every grey level, capture each distance with the board shifted through the levels.
// Not for the real-time path (it allocates).
class CalibrationBuilder {
 public:
  CalibrationBuilder(const CameraIntrinsics& intrinsics, const CalibrationBuildParams& params = {});

  // Throws std::invalid_argument for a level map of the wrong size, a level out of range or
  // an unusable distance, or a board already begun.
  void begin_board(double distance_mm, const std::vector<std::int8_t>& level_per_pixel);
  // Frames of another size are ignored (returns false).
  bool add_frame(const Frame& frame);
  void end_board();

  [[nodiscard]] int boards() const { return static_cast<int>(boards_.size()); }
  // nullopt with a reason when a knot lacks data, two knots coincide, or no board was given.
  [[nodiscard]] std::optional<DistanceCalibration> build(std::string& error) const;

 private:
  struct Board {
    double distance_mm;
    std::vector<std::int8_t> level;
    std::vector<float> error_mm;   // mean measured - true; NaN where unusable
    std::vector<float> amplitude;  // mean amplitude
    std::vector<float> true_mm;    // true radial distance
  };
  // The distinct board distances (within 1 mm), ascending; empty (and error) if more than 8.
  [[nodiscard]] std::vector<double> layer_distances(std::string& error) const;
  // One block's knots (mean amplitude, mean error per grey level) at one distance layer, and
  // the layer's mean true distance; false (and error) without enough pixels or with two grey
  // levels of the same amplitude.
  bool fill_block_layer(DistanceCalibration& cal, int bx, int by, int layer, const std::vector<double>& layer_d,
                        std::string& error) const;
  // The per-pixel offset: what the block table leaves, amplitude^2-weighted over the boards.
  void fill_pixel_offsets(DistanceCalibration& cal) const;
  CalibrationBuildParams params_;
  RayTable rays_;
  std::vector<Board> boards_;
  bool open_ = false;
  int open_frames_ = 0;
  std::vector<double> sum_d_, sum_a_;
  std::vector<std::uint32_t> count_;
};

// The calibration board: a plane perpendicular to the optical axis at z = distance_mm (camera
// coordinates), with vertical stripes (constant along image columns) of grey levels 0..levels-1,
// stripe k = floor(x / stripe_width_mm + shift_stripes) at camera x, level k mod levels. The
// simulator's board scene is this board (drivers/sim/sim_phantom.hpp); a real one is mounted so.
struct StripedBoard {
  double distance_mm = 1200.0;
  double stripe_width_mm = 100.0;
  double shift_stripes = 0.0;  // the pattern moved by this many stripe widths along +x
};
// The grey level each pixel of the camera sees on the board (the level map begin_board takes).
// The caller checks stripe_width_mm > 0 and levels >= 1 (std::invalid_argument otherwise).
[[nodiscard]] std::vector<std::int8_t> striped_board_levels(const CameraIntrinsics& camera, const StripedBoard& board,
                                                            int levels = 8);

}  // namespace respgate
