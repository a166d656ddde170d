#pragma once
// Temporal-variance filter against flying pixels (DESIGN.md, "Noise").
//
// A pixel at a depth edge sees both sides; its depth jumps between foreground, background
// and mixtures from frame to frame ("flying pixel"). A surface pixel only shows the camera's
// noise (and breathing, which moves the surface by a few mm per second: well below the
// noise over the short window). So the per-pixel variance over the last `frames` frames
// separates the two: a pixel whose variance exceeds the threshold is invalidated (depth 0)
// in the current frame.
//   kRelative: variance > relative_threshold * sigma(a)^2, sigma(a) from the noise model at
//              the pixel's current amplitude a. The test adapts to each pixel's own noise
//              (bright near surfaces are tested tightly, the dark floor loosely).
//   kAbsolute: variance > absolute_threshold_mm2.
// The window holds the depth this filter receives (after the invalid-pixel mask, before any
// smoothing); invalid samples (0) are not counted. A pixel with fewer than min_samples valid
// samples in its window passes unchanged (warm-up at the start and after a reset; its
// variance is not known yet). An invalid pixel stays invalid.
// The filter only removes pixels, it never changes a depth: it adds no delay to the signals.
// A real, fast motion of the scene (the patient moves) also raises the variance there; those
// pixels are invalidated while the motion lasts plus `frames` frames, which is the right
// reaction for gating (the region's point count drops; the gate's quality check sees it).
//
// State: a ring of `frames` depth planes (u16) and per-pixel integer running sums of the
// valid samples and their squares, all sized at construction; apply() is O(1) per pixel,
// exact (integers: no drift over months) and does not allocate.
#include <cstdint>
#include <vector>

#include "core/camera/frame.hpp"
#include "core/filters/noise_model.hpp"

namespace respgate {

enum class VarianceThreshold { kRelative, kAbsolute };

struct TemporalVarianceParams {
  bool enabled = true;
  int frames = 8;       // window: 0.4 s at 20 Hz
  int min_samples = 3;  // fewer valid samples in the window: the pixel passes
  VarianceThreshold mode = VarianceThreshold::kRelative;
  // kRelative: variance / sigma(a)^2. 16 (std dev over 4 sigma) rather than a tighter 4: with
  // a camera noisier than its noise model, a tight threshold drops random valid pixels every
  // frame, and the holes make the volume signal noisy (measured: volume correlation ~0 at 10 mm
  // noise with 4, 0.95 with 16; see tests/eval).
  double relative_threshold = 16.0;
  double absolute_threshold_mm2 = 400.0;  // kAbsolute: variance in mm^2
  DepthNoiseModel noise;
  static constexpr int kMaxFrames = 64;

  bool operator==(const TemporalVarianceParams&) const = default;
};

// Whether apply() may take 4 pixels at a time where the CPU has AVX2 (the same integer sums
// and the same IEEE double operations: the same output bit for bit), or only the plain loop.
enum class VarianceVectors { kWidest, kNone };

class TemporalVarianceFilter {
 public:
  TemporalVarianceFilter(const TemporalVarianceParams& params, int width, int height,
                         VarianceVectors vectors = VarianceVectors::kWidest);
  // Adds the frame's depth to the window and invalidates the pixels whose variance is too
  // high. The frame must have the size given at construction (otherwise nothing is done
  // and false is returned).
  bool apply(Frame& frame);
  // Forgets the history (a new session, a jump in the frame sequence).
  void reset();
  // Pixels invalidated by the last apply().
  [[nodiscard]] std::size_t last_removed() const { return last_removed_; }

 private:
  // The thresholds of one apply(), in LSB^2 (see apply()).
  struct Thresholds {
    double rel_k = 0.0;
    double abs_lsb2 = 0.0;
    bool relative = true;
    std::uint32_t min_samples = 2;
  };
  // Pixels [from, to) of the frame: the window moves on, too-variable ones are invalidated.
  // Return how many were invalidated.
  std::size_t update_plain(std::size_t from, std::size_t to, const Thresholds& t, std::uint16_t* plane,
                           std::uint16_t* depth, const std::uint16_t* amp);
  std::size_t update_avx2(std::size_t to, const Thresholds& t, std::uint16_t* plane, std::uint16_t* depth,
                          const std::uint16_t* amp);

  TemporalVarianceParams p_;
  bool use_avx2_ = false;
  int width_, height_;
  std::size_t n_;
  std::vector<std::uint16_t> ring_;  // frames planes of n_ pixels; plane head_ is the oldest
  std::vector<std::uint32_t> sum_;   // of the valid samples in the window, LSB
  std::vector<std::uint64_t> sum2_;  // of their squares, LSB^2
  std::vector<std::uint8_t> count_;  // valid samples in the window
  int head_ = 0;
  std::size_t last_removed_ = 0;
};

}  // namespace respgate
