// The availability benchmark's judgement of the truth: the end-exhale level and regularity.
#include <algorithm>
#include <vector>

#include <catch2/catch.hpp>

#include "drivers/sim/synthetic_breathing.hpp"
#include "tests/eval/availability_truth.hpp"

namespace respgate {
namespace {

constexpr double kFrameRate_hz = 20.0;

std::vector<double> frames_of(const BreathingWaveform& w, double seconds) {
  std::vector<double> truth;
  for (int k = 0; k < static_cast<int>(seconds * kFrameRate_hz); ++k) truth.push_back(w.at(k / kFrameRate_hz));
  return truth;
}

SyntheticBreathing regular_breathing(BreathingDwell dwell) {
  SyntheticBreathing p;
  p.amplitude_mm = 4.0;
  p.rate_bpm = 15.0;
  p.dwell = dwell;
  p.duration_s = 90.0;
  return p;
}

}  // namespace

TEST_CASE("regular breathing with either dwell is regular, its end-exhale level is full exhale") {
  for (const auto dwell : {BreathingDwell::kEndExhale, BreathingDwell::kEndInhale}) {
    const std::vector<double> truth = frames_of(synthetic_waveform(regular_breathing(dwell)), 90.0);
    const eval::TruthJudgement j = eval::judge_truth(truth, kFrameRate_hz);
    CHECK(std::count(j.regular.begin(), j.regular.end(), false) == 0);
    for (const double level : j.end_exhale_level) REQUIRE(level == Approx(0.0).margin(0.3));
  }
}

TEST_CASE("a breath hold and a cycle of double depth are irregular, the cycles around them are not") {
  std::vector<double> truth = frames_of(synthetic_waveform(regular_breathing(BreathingDwell::kEndExhale)), 90.0);
  const auto at = [](double t_s) { return static_cast<std::size_t>(t_s * kFrameRate_hz); };
  for (std::size_t i = at(40.0); i < at(52.0); ++i) truth[i] = 3.0;   // held near inhale for 12 s
  for (std::size_t i = at(70.0); i < at(74.0); ++i) truth[i] *= 2.5;  // one deep breath
  const eval::TruthJudgement j = eval::judge_truth(truth, kFrameRate_hz);
  CHECK_FALSE(j.regular[at(46.0)]);
  CHECK_FALSE(j.regular[at(72.0)]);
  CHECK(j.regular[at(20.0)]);
  CHECK(j.regular[at(62.0)]);
}

}  // namespace respgate
