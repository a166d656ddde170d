#include "core/signals/breathing_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace respgate {

namespace {
constexpr std::size_t kStride = kMaxRegions;  // samples per ring entry
}  // namespace

const char* breathing_type_name(BreathingType t) {
  switch (t) {
    case BreathingType::kChest: return "chest";
    case BreathingType::kAbdominal: return "abdominal";
    case BreathingType::kUnknown: break;
  }
  return "unknown";
}

BreathingAnalyzer::BreathingAnalyzer(BreathingAnalysisParams params) : params_(params) {
  const double samples = std::ceil(std::max(0.0, params_.energy_window_s) * std::max(1.0, params_.max_frame_rate_hz));
  capacity_ = static_cast<std::size_t>(samples) + 2;
  t_ns_.assign(capacity_, 0);
  x_.assign(capacity_ * kStride, 0.0f);
}

void BreathingAnalyzer::configure(const SessionGeometry& geometry) {
  region_count_ = std::clamp(geometry.region_count, 0, kMaxRegions);
  abdominal_share_.fill(0.0);
  for (int r = 0; r < region_count_; ++r)
    abdominal_share_[static_cast<std::size_t>(r)] = geometry.regions[static_cast<std::size_t>(r)].abdominal_share;
  reset();
}

void BreathingAnalyzer::reset() {
  head_ = size_ = 0;
  have_first_ = false;
  result_ = BreathingAnalysisResult{};
}

const BreathingAnalysisResult& BreathingAnalyzer::update(std::int64_t t_ns,
                                                         const std::array<RegionSignal, kMaxRegions>& signals) {
  if (have_first_ && size_ > 0) {
    const std::size_t newest = (head_ + size_ - 1) % capacity_;
    if (t_ns < t_ns_[newest]) reset();  // time went back: a new recording, start over
  }
  if (!have_first_) {
    first_t_ns_ = t_ns;
    have_first_ = true;
  }
  // Append, dropping the oldest when full.
  if (size_ == capacity_) {
    head_ = (head_ + 1) % capacity_;
    --size_;
  }
  const std::size_t slot = (head_ + size_) % capacity_;
  t_ns_[slot] = t_ns;
  const auto regions = static_cast<std::size_t>(region_count_);
  for (std::size_t r = 0; r < regions; ++r) x_[slot * kStride + r] = signals[r].displacement_mm;
  ++size_;
  // Expire samples older than the window.
  const auto window_ns = static_cast<std::int64_t>(params_.energy_window_s * 1e9);
  while (size_ > 0 && t_ns - t_ns_[head_] > window_ns) {
    head_ = (head_ + 1) % capacity_;
    --size_;
  }

  // Two passes over the window per region: mean, then squared deviations (and the squared
  // second differences, for the noise).
  result_.energy_mm2.fill(0.0f);
  double f_all = 0.0, f_abdomen = 0.0, noise_all = 0.0;
  bool enough = regions > 0;
  for (std::size_t r = 0; r < regions; ++r) {
    double sum = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < size_; ++k) {
      const float v = x_[((head_ + k) % capacity_) * kStride + r];
      if (std::isfinite(v)) {
        sum += v;
        ++count;
      }
    }
    if (2 * count < size_ || count == 0) {
      enough = false;
      continue;
    }
    const double mean = sum / static_cast<double>(count);
    double energy = 0.0, d2_sum = 0.0;
    std::size_t d2_count = 0;
    float v1 = std::numeric_limits<float>::quiet_NaN(), v2 = v1;  // the two samples before
    for (std::size_t k = 0; k < size_; ++k) {
      const float v = x_[((head_ + k) % capacity_) * kStride + r];
      if (std::isfinite(v)) energy += (v - mean) * (v - mean);
      if (std::isfinite(v) && std::isfinite(v1) && std::isfinite(v2)) {
        const double d2 = static_cast<double>(v) - 2.0 * v1 + v2;
        d2_sum += d2 * d2;
        ++d2_count;
      }
      v2 = v1;
      v1 = v;
    }
    result_.energy_mm2[r] = static_cast<float>(energy);
    f_all += energy;
    f_abdomen += abdominal_share_[r] * energy;
    // Second differences hold the noise (6 sigma^2 for white noise) and hardly any breathing.
    if (d2_count > 0) noise_all += static_cast<double>(count) * d2_sum / (6.0 * static_cast<double>(d2_count));
  }
  const bool window_full = t_ns - first_t_ns_ >= window_ns;
  if (enough && window_full && f_all > 0.0) {
    result_.alpha = static_cast<float>(f_abdomen / f_all);
    const BreathingType type = f_abdomen / f_all > params_.lambda ? BreathingType::kAbdominal : BreathingType::kChest;
    // A window without breathing energy well above the noise (a long pause at a slow rate, a
    // breath hold) says nothing about the type: the last one stays.
    if (f_all > params_.min_signal_to_noise * noise_all) result_.type = type;
  } else {
    result_.alpha = std::numeric_limits<float>::quiet_NaN();
    result_.type = BreathingType::kUnknown;
  }
  return result_;
}

}  // namespace respgate
