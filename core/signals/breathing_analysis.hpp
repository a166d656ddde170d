#pragma once
// Breathing type: chest or abdominal breathing, from the energy of the regions' signals.
//
// Per region k, the energy F_k is the sum, over the samples of the last T seconds
// (energy_window_s), of the mean-corrected displacement squared (mm^2): F_k = sum (x - mean)^2.
// alpha = F_abdomen / F_all, where F_all sums all regions and F_abdomen weighs each region by
// its abdominal share (RegionBox::abdominal_share, the share of its extent along the body on
// the feet-side half of the torso): for the two halves alpha = F_abdomen / (F_abdomen +
// F_thorax); for a grid the feet-side rows count as abdominal and a row across the midline
// counts half; custom regions by the same rule. Abdominal breathing if alpha > lambda, else
// chest. alpha is unknown (NaN) until T seconds of samples have been seen since the session
// geometry was set, when a region has valid displacements for less than half of the window's
// samples, or when there is no energy at all; the type is then unknown too.
//
// T = 5 s by default (it was 20 s): alpha compares regions that breathe with the same cycles,
// so it does not need whole breaths in the window, and after a change of breathing type the
// classification follows within about 0.75 T (the share of the window that must hold the new
// type before alpha crosses lambda, for a 10 mm vs 3 mm switch). Measured on the phantom
// (respgate-eval, 120 s session switching at 60 s, judged after 20 s): 20 s -> 81.9 % of frames
// correct, 5 s -> 96.1 % (the type follows the switch within about 4 s).
// A short window may hold no breathing at all (the end-exhale pause at 3/min lasts seconds, a
// breath hold, a rigid object): the type is only decided from a window whose energy exceeds
// min_signal_to_noise times its noise energy (estimated from second differences, which hold
// the noise and hardly any breathing); otherwise the last type stays (unknown if none yet).
//
// Fixed rings sized at construction (energy_window_s * max_frame_rate_hz samples): update()
// allocates nothing. At a higher frame rate the oldest samples fall out early (the window
// is then shorter than T). Same samples, same results (no running sums that drift).
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/scene/body_geometry.hpp"
#include "core/signals/region_signals.hpp"

namespace respgate {

enum class BreathingType : std::uint8_t { kUnknown, kChest, kAbdominal };
const char* breathing_type_name(BreathingType t);  // "unknown", "chest", "abdominal"

struct BreathingAnalysisParams {
  double energy_window_s = 5.0;  // T
  double lambda = 0.7;           // abdominal if alpha > lambda
  // The type is decided only from a window with this much more energy than noise energy (white
  // noise alone gives 1, noise through the signals' smoothing at its strongest about 2.4).
  double min_signal_to_noise = 10.0;
  double max_frame_rate_hz = 100.0;  // sizes the rings

  bool operator==(const BreathingAnalysisParams&) const = default;
};

struct BreathingAnalysisResult {
  std::array<float, kMaxRegions> energy_mm2{};            // F_k over the window (0 while unknown)
  float alpha = std::numeric_limits<float>::quiet_NaN();  // F_abdomen / F_all; NaN while unknown
  BreathingType type = BreathingType::kUnknown;
};

class BreathingAnalyzer {
 public:
  explicit BreathingAnalyzer(BreathingAnalysisParams params = {});
  // Starts over with the regions of a (new) session geometry.
  void configure(const SessionGeometry& geometry);
  void reset();
  // One frame's signals (displacement_mm; NaN counts as missing).
  const BreathingAnalysisResult& update(std::int64_t t_ns, const std::array<RegionSignal, kMaxRegions>& signals);
  [[nodiscard]] const BreathingAnalysisResult& result() const { return result_; }
  [[nodiscard]] const BreathingAnalysisParams& params() const { return params_; }

 private:
  BreathingAnalysisParams params_;
  std::size_t capacity_ = 0;
  std::vector<std::int64_t> t_ns_;   // ring of sample times
  std::vector<float> x_;             // ring of samples, kMaxRegions per entry
  std::size_t head_ = 0, size_ = 0;  // head_: oldest
  std::int64_t first_t_ns_ = 0;
  bool have_first_ = false;
  int region_count_ = 0;
  std::array<double, kMaxRegions> abdominal_share_{};
  BreathingAnalysisResult result_;
};

}  // namespace respgate
