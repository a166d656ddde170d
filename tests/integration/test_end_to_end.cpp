// End to end: respgated on the simulated phantom, loopback DDS, a subscriber in this test.
//   - decisions arrive at the frame rate, one per frame, none missing;
//   - beam_enable follows the window as the phantom breathes (checked against the phantom's
//     ground truth, recomputed here from the same configuration: the phantom is deterministic);
//   - after the phantom stops delivering frames, HOLD (no_fresh_frame) within two frame periods;
//   - SIGTERM ends the daemon cleanly with a final HOLD (shutting_down).
// Prints the capture-to-subscriber latency it observed.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "tests/support/statistics.hpp"

using namespace respgate;

namespace {

using test::now_ns;

struct Received {
  respgate_v1_GatingDecision decision;
  std::int64_t received_ns;
};

constexpr double kRateHz = 20.0;
constexpr std::int64_t kPeriodNs = 50'000'000;
constexpr double kStopAfterS = 30.0;
constexpr std::uint64_t kLastFrameSeq = static_cast<std::uint64_t>(kStopAfterS * kRateHz);  // frames 1..600
constexpr double kWindowLower = -1.0, kWindowUpper = 3.0;
constexpr double kHysteresis = 0.2;  // the gate's default: staying on is allowed this far outside

const char* kConfig = R"(
[daemon]
room_id = "e2e"
[sim]
frame_rate_hz = 20.0
rate_bpm = 15.0
abdomen_amplitude_mm = 10.0
seed = 42
stop_after_s = 30.0
[gate]
region = "abdomen"
window_lower = -1.0
window_upper = 3.0
required_regular_cycles = 2
arm_at_start = true
)";

}  // namespace

TEST_CASE("respgated gates the simulated phantom end to end over loopback DDS") {
  const int domain = 100 + static_cast<int>(getpid() % 100);
  const std::string config_path = test::temp_path("e2e.toml");
  test::write_file(config_path, kConfig);

  ipc::Participant participant(ipc::Partition::room("e2e"), static_cast<dds_domainid_t>(domain));
  const auto dqos = ipc::qos::decision_reader(std::chrono::nanoseconds(kPeriodNs));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, dqos.get());

  test::ChildProcess daemon({test::respgated_path(), "--config", config_path},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("e2e.log"));
  REQUIRE(daemon.started());

  std::vector<Received> got;
  const std::int64_t start = now_ns();
  std::int64_t stale_seen_ns = 0;
  while (now_ns() - start < 60'000'000'000) {
    decisions.take_each(
        std::chrono::milliseconds(100), [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
          if (ipc::bounded_view(d.room_id) != "e2e") return;
          got.push_back({d, now_ns()});
          // The phantom's stop (a late frame on a loaded machine also holds, earlier: not that one).
          if ((d.hold_reasons & kHoldNoFreshFrame) && stale_seen_ns == 0 && d.frame_seq >= kLastFrameSeq)
            stale_seen_ns = now_ns();
        });
    if (stale_seen_ns && now_ns() - stale_seen_ns > 1'000'000'000) break;
  }
  daemon.signal(SIGTERM);
  // The final HOLD of a clean shutdown.
  bool shutdown_hold = false;
  const std::int64_t stop_start = now_ns();
  while (!shutdown_hold && now_ns() - stop_start < 5'000'000'000) {
    decisions.take_each(std::chrono::milliseconds(100),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                          if ((d.hold_reasons & kHoldShuttingDown) && !d.beam_enable) shutdown_hold = true;
                        });
  }
  const int exit_code = daemon.wait_exit(std::chrono::seconds(10));
  INFO("daemon log:\n" << daemon.log());
  CHECK(exit_code == 0);
  CHECK(shutdown_hold);
  REQUIRE(stale_seen_ns != 0);

  // Split: decisions on frames, and the ones after the phantom stopped.
  std::vector<respgate_v1_GatingDecision> framed;
  std::vector<double> latency_ms;
  for (const auto& r : got) {
    if (r.decision.hold_reasons & (kHoldNoFreshFrame | kHoldShuttingDown)) continue;
    framed.push_back(r.decision);
    latency_ms.push_back(static_cast<double>(r.received_ns - r.decision.capture_ns) * 1e-6);
  }
  REQUIRE(framed.size() > 400);
  // At 200x200 and 20 Hz processing keeps up: late frames (processing_overrun) are rare.
  std::size_t late = 0;
  for (const auto& d : framed) late += (d.hold_reasons & kHoldOverrun) ? 1 : 0;
  INFO(late << " of " << framed.size() << " frames decided late");
  CHECK(late < framed.size() / 10);

  {  // one decision per frame at the frame rate, none missing
    for (std::size_t i = 1; i < framed.size(); ++i) {
      CHECK(framed[i].frame_seq == framed[i - 1].frame_seq + 1);
      CHECK(framed[i].decision_seq > framed[i - 1].decision_seq);
    }
    const double span_s = static_cast<double>(framed.back().capture_ns - framed.front().capture_ns) * 1e-9;
    const double rate_hz = static_cast<double>(framed.size() - 1) / span_s;
    INFO("decision rate " << rate_hz << " Hz over " << span_s << " s");
    CHECK(std::abs(rate_hz - kRateHz) < 1.0);
  }

  {  // beam_enable follows the window as the phantom breathes
    // The phantom's truth for every frame, from the same configuration.
    PhantomConfig pc;
    pc.frame_rate_hz = kRateHz;
    pc.rate_bpm = 15.0;
    pc.abdomen_amplitude_mm = 10.0;
    pc.seed = 42;
    pc.realtime_pacing = false;
    SimPhantom phantom(pc);
    const auto& channels = phantom.truth_channels();
    const auto abdomen = static_cast<std::size_t>(
        std::find(channels.begin(), channels.end(), "abdomen.displacement_mm") - channels.begin());
    REQUIRE(abdomen < channels.size());
    Frame frame;
    frame.resize(phantom.intrinsics().width, phantom.intrinsics().height);
    std::map<std::uint64_t, double> truth_mm;
    const std::uint64_t last_seq = framed.back().frame_seq;
    for (std::uint64_t s = 1; s <= last_seq; ++s) {
      REQUIRE(phantom.read(frame, std::chrono::milliseconds(10)) == ReadStatus::kFrame);
      truth_mm[frame.seq] = frame.truth[abdomen];
    }

    // The surrogate is the abdomen plane's mean rise, smaller than the crest rise the truth
    // channel gives: relate the two by least squares (gain and offset, as the method does)
    // over the frames after learning, then judge the beam against the truth in surrogate units.
    double st = 0, sg = 0, stt = 0, stg = 0, sgg = 0;
    int learned = 0;
    for (const auto& d : framed) {
      if (d.hold_reasons & kHoldLearning) continue;
      const double t = truth_mm[d.frame_seq], g = d.gating_signal;
      st += t, sg += g, stt += t * t, stg += t * g, sgg += g * g;
      ++learned;
    }
    REQUIRE(learned > 200);
    const double n = learned;
    const double cov = stg / n - st / n * sg / n, var_t = stt / n - st / n * st / n, var_g = sgg / n - sg / n * sg / n;
    const double gain = cov / var_t, correlation = cov / std::sqrt(var_t * var_g);
    INFO("surrogate = " << gain << " * true abdomen rise + c, correlation " << correlation);
    CHECK(correlation > 0.95);
    CHECK(gain > 0.2);

    int on = 0, held_out_of_window = 0;
    double on_truth_max = 0.0, on_truth_sum = 0.0, out_truth_sum = 0.0;
    for (const auto& d : framed) {
      CHECK(d.beam_enable == (d.hold_reasons == 0));
      if (d.beam_enable) {
        ++on;
        CHECK(d.gating_signal >= kWindowLower - kHysteresis);
        CHECK(d.gating_signal <= kWindowUpper + kHysteresis);
        on_truth_max = std::max(on_truth_max, truth_mm[d.frame_seq]);
        on_truth_sum += truth_mm[d.frame_seq];
      } else if (d.hold_reasons == kHoldOutOfWindow) {
        ++held_out_of_window;
        out_truth_sum += truth_mm[d.frame_seq];
      }
    }
    const double on_mean = on_truth_sum / std::max(on, 1);
    const double out_mean = out_truth_sum / std::max(held_out_of_window, 1);
    const double window_top_in_truth_mm = kWindowUpper / gain;
    INFO(on << " frames beam on (true abdomen rise mean " << on_mean << " mm, max " << on_truth_max
            << " mm; window top " << window_top_in_truth_mm << " mm of true rise), " << held_out_of_window
            << " held out of window (true rise mean " << out_mean << " mm)");
    CHECK(on > 50);
    CHECK(held_out_of_window > 50);
    // Beam on near exhale, off near inhale, as the truth says; never on well above the window
    // (1.5 mm of true rise allow for noise and the baseline estimate).
    CHECK(on_mean < out_mean - 3.0);
    CHECK(on_truth_max < window_top_in_truth_mm + 1.5);
    std::printf(
        "e2e: duty cycle %.1f%% of %zu frames; surrogate gain %.3f, correlation %.4f with the truth; true rise "
        "while beam on: mean %.2f mm, max %.2f mm (window top %.2f mm)\n",
        100.0 * on / static_cast<double>(framed.size()), framed.size(), gain, correlation, on_mean, on_truth_max,
        window_top_in_truth_mm);
  }

  {  // HOLD within two frame periods after the phantom stops
    const respgate_v1_GatingDecision* last_framed = &framed.back();
    const respgate_v1_GatingDecision* first_stale = nullptr;
    for (const auto& r : got)
      if ((r.decision.hold_reasons & kHoldNoFreshFrame) && r.decision.frame_seq >= kLastFrameSeq) {
        first_stale = &r.decision;
        break;
      }
    REQUIRE(first_stale != nullptr);
    CHECK_FALSE(first_stale->beam_enable);
    // Both in the daemon's monotonic clock: the last frame's processing vs the HOLD.
    const double hold_after_ms = static_cast<double>(first_stale->decision_ns - last_framed->capture_ns) * 1e-6;
    INFO("HOLD " << hold_after_ms << " ms after the last frame's capture");
    CHECK(hold_after_ms <= 2.0 * static_cast<double>(kPeriodNs) * 1e-6);
    CHECK(last_framed->frame_seq == kLastFrameSeq);
    std::printf("e2e: HOLD %.1f ms after the last frame (frame period %.0f ms)\n", hold_after_ms,
                static_cast<double>(kPeriodNs) * 1e-6);
  }

  std::printf("e2e: capture-to-subscriber latency over %zu decisions: median %.2f ms, p99 %.2f ms, max %.2f ms\n",
              latency_ms.size(), test::percentile(latency_ms, 0.5), test::percentile(latency_ms, 0.99),
              test::percentile(latency_ms, 1.0));
}
