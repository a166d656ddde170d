#include "daemon/respgated/publisher_loop.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/gating/qualification.hpp"
#include "daemon/respgated/commands.hpp"
#include "daemon/respgated/dds_messages.hpp"
#include "daemon/respgated/duplicate_daemon.hpp"
#include "daemon/respgated/health_report.hpp"
#include "daemon/respgated/latency_window.hpp"
#include "daemon/respgated/realtime.hpp"
#include "drivers/clock.hpp"
#include "ipc/dds_error.hpp"
#include "ipc/qos.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

#include <spdlog/spdlog.h>

namespace respgate {

namespace {

constexpr std::int64_t kLatencyWindow_ns = 60'000'000'000;  // DaemonStatus.capture_to_publish_p99_us

// Room for twice the decisions a minute of frames brings (frame rates vary a little).
std::size_t latency_capacity(std::int64_t frame_period_ns) {
  return static_cast<std::size_t>(2 * kLatencyWindow_ns / std::max<std::int64_t>(frame_period_ns, 1'000'000)) + 64;
}

// How long a replay's publisher waits for room in the recorder's ring before it counts the
// decision as not recorded.
constexpr std::int64_t kRecorderWait_ns = 5'000'000'000;

class Publisher {
 public:
  Publisher(ipc::Participant& participant, SharedState& state, const PublisherOptions& options)
      : state_(state),
        options_(options),
        decision_qos_(ipc::qos::decision_writer(std::chrono::nanoseconds(options.frame_period_ns))),
        sample_qos_(ipc::qos::sample_writer()),
        status_qos_(ipc::qos::status_writer()),
        decisions_(participant, decision_qos_.get()),
        samples_(participant, sample_qos_.get()),
        status_(participant, status_qos_.get()),
        gating_region_(options.gating_region),
        gating_quantity_(options.gating_quantity),
        latency_(kLatencyWindow_ns, latency_capacity(options.frame_period_ns)) {
    timings_ns_.reserve(4096);
  }

  void publish(const FrameResult& result, std::int64_t now_ns) {
    const bool stale =
        options_.stale_after_ns > 0 && result.has_frame && now_ns - result.capture_ns > options_.stale_after_ns;
    if (!stale) return publish_as_decided(result, now_ns);
    stale_ = result;  // fixed-size copy: nothing allocated
    stale_.beam_enable = false;
    stale_.hold_reasons |= kHoldOverrun;
    stale_.qualified = false;
    stale_.cycle_completed = false;
    state_.overruns.fetch_add(1, std::memory_order_relaxed);
    publish_as_decided(stale_, now_ns);
  }

  void publish_as_decided(const FrameResult& r, std::int64_t now_ns) {
    // The surrogate can change by command: the result names the one it used.
    if (r.gating_region_index >= 0 && static_cast<std::size_t>(r.gating_region_index) < options_.region_names.size()) {
      gating_region_ = options_.region_names[static_cast<std::size_t>(r.gating_region_index)];
      gating_quantity_ = r.gating_quantity == GatingQuantity::kVolume ? "volume_ml" : "displacement_mm";
    }
    if (r.gating_region_index >= 0) {  // a pipeline result: the gate's mode and breath-hold counts
      gate_mode_ = r.gate_mode;
      breath_holds_ = r.breath_holds;
      last_hold_s_ = r.last_hold_s;
      total_hold_s_ = r.total_hold_s;
    }
    DecisionContext ctx{options_.room_id, gating_region_, gating_quantity_, ++decision_seq_, now_ns, utc_ns()};
    ctx.qualified_since_seq = qualification_.update(ctx.decision_seq, r.qualified, r.cycle_completed);
    const respgate_v1_GatingDecision d = to_decision(r, ctx);
    try {
      decisions_.write(d);
      if (r.has_frame) {
        // Capture wall-clock time from the monotonic capture time and the current offset.
        const std::int64_t capture_utc = ctx.decision_utc_ns - (now_ns - r.capture_ns);
        samples_.write(to_sample(r, options_.room_id, options_.region_names, capture_utc, region_storage_));
      }
      if (r.has_frame) latency_.add(now_ns, monotonic_ns() - r.capture_ns);  // capture to written
      state_.decisions_published.fetch_add(1, std::memory_order_relaxed);
      state_.last_decision_published_ns.store(now_ns, std::memory_order_relaxed);
      state_.last_hold_reasons.store(d.hold_reasons, std::memory_order_relaxed);
      last_seq_ = r.seq;
      log_transition(d);
    } catch (const ipc::DdsError& e) {
      state_.publish_errors.fetch_add(1, std::memory_order_relaxed);
      spdlog::error("publishing decision {}: {}", decision_seq_, e.what());
    }
    // Recorded whether or not DDS took it: the file says what was decided.
    last_capture_ns_ = r.capture_ns;
    record(r);
  }

  // To the recorder; see PublisherOptions::wait_for_recorder. The wait is bounded (a recorder
  // that failed) and beats the publisher's heartbeat.
  void record(const FrameResult& r) {
    if (!options_.record) return;
    const std::int64_t give_up_ns = monotonic_ns() + kRecorderWait_ns;
    while (true) {
      const std::uint32_t seen = state_.publisher_wakeup.epoch();
      const bool taken = options_.record->try_push(r);
      state_.recorder_wakeup.notify();
      if (taken) return;
      const std::int64_t now_ns = monotonic_ns();
      if (!options_.wait_for_recorder || now_ns > give_up_ns) break;
      state_.publisher.beat(now_ns);
      state_.publisher_wakeup.wait_for(seen, options_.frame_period_ns);
    }
    state_.decisions_not_recorded.fetch_add(1, std::memory_order_relaxed);
  }

  // A decision made here, not by processing: watchdog or shutdown.
  void publish_hold(HoldMask reasons, std::int64_t now_ns) {
    FrameResult r;
    r.seq = last_seq_;
    r.capture_ns = last_capture_ns_;  // keeps the recorded times monotonic
    r.has_frame = false;
    r.hold_reasons = reasons;
    r.beam_enable = false;
    r.gate_mode = gate_mode_;
    r.breath_holds = breath_holds_;
    r.last_hold_s = last_hold_s_;
    r.total_hold_s = total_hold_s_;
    publish(r, now_ns);
  }

  void collect_timings(TimingRing& ring) {
    std::uint32_t t = 0;
    while (ring.try_pop(t))
      if (timings_ns_.size() < timings_ns_.capacity()) timings_ns_.push_back(t);
  }

  void publish_status(std::int64_t now_ns, const char* state_name) {
    respgate_v1_DaemonStatus s{};
    ipc::copy_bounded(s.room_id, options_.room_id);
    s.status_ns = now_ns;
    s.status_utc_ns = utc_ns();
    s.wire_version = respgate_v1_WIRE_VERSION;
    ipc::copy_bounded(s.version, options_.version);
    ipc::copy_bounded(s.source, options_.source_description);
    ipc::copy_bounded(s.state, state_name);
    s.armed = state_.armed.load();
    const std::uint64_t received = state_.frames_received.load();
    const double elapsed_s = last_status_ns_ > 0 ? static_cast<double>(now_ns - last_status_ns_) * 1e-9 : 0.0;
    s.frame_rate_hz = elapsed_s > 0 ? static_cast<double>(received - last_received_) / elapsed_s : 0.0;
    last_received_ = received;
    last_status_ns_ = now_ns;
    s.frames_received = received;
    s.frames_dropped = state_.frames_dropped.load();
    s.decisions_published = state_.decisions_published.load();
    s.samples_dropped = state_.results_dropped.load();
    if (!timings_ns_.empty()) {
      auto mid = timings_ns_.begin() + static_cast<std::ptrdiff_t>(timings_ns_.size() / 2);
      std::nth_element(timings_ns_.begin(), mid, timings_ns_.end());
      s.processing_p50_us = static_cast<float>(*mid) * 1e-3f;
      s.processing_max_us = static_cast<float>(*std::max_element(timings_ns_.begin(), timings_ns_.end())) * 1e-3f;
      timings_ns_.clear();
    }
    s.hold_reasons = state_.last_hold_reasons.load();
    s.realtime_scheduling = state_.realtime_acquisition.load() && state_.realtime_processing.load();
    s.source_reopens = state_.source_reopens.load();
    s.secured = options_.secured;
    static constexpr const char* kRecordingNames[] = {"off", "ok", "failed"};
    const int recording = std::clamp(state_.recording.load(), 0, 2);
    ipc::copy_bounded(s.recording, kRecordingNames[recording]);
    const std::shared_ptr<const std::string> later_file = state_.recording_file.load();
    ipc::copy_bounded(s.recording_file, later_file ? *later_file : options_.recording_file);
    s.frames_not_recorded = state_.frames_not_recorded.load();
    s.decisions_not_recorded = state_.decisions_not_recorded.load();
    s.recording_bytes = state_.recording_bytes.load();
    s.commands_rate_limited = state_.commands_rate_limited.load();
    s.capture_to_publish_p99_us = static_cast<float>(latency_.p99_ns(now_ns)) * 1e-3f;
    ipc::copy_bounded(s.gate_mode, gate_mode_name(gate_mode_));
    s.breath_holds = breath_holds_;
    s.last_hold_s = static_cast<float>(last_hold_s_);
    s.breath_hold_total_s = static_cast<float>(total_hold_s_);
    try {
      status_.write(s);
    } catch (const ipc::DdsError& e) {
      spdlog::error("publishing status: {}", e.what());
    }
  }

 private:
  void log_transition(const respgate_v1_GatingDecision& d) {
    if (d.hold_reasons == last_logged_reasons_ && !first_) return;
    // The beam going in and out of the window is the normal breathing rhythm: debug level.
    const bool routine = !first_ && ((d.hold_reasons ^ last_logged_reasons_) & ~HoldMask{kHoldOutOfWindow}) == 0;
    first_ = false;
    last_logged_reasons_ = d.hold_reasons;
    spdlog::log(routine ? spdlog::level::debug : spdlog::level::info, "decision {} (frame {}): {} [{}]", d.decision_seq,
                d.frame_seq, d.beam_enable ? "BEAM ON" : "HOLD", describe_hold_reasons(d.hold_reasons));
  }

  GateMode gate_mode_ = GateMode::kAmplitude;  // of the newest pipeline result
  std::uint32_t breath_holds_ = 0;
  double last_hold_s_ = 0.0, total_hold_s_ = 0.0;

 public:
  // The breath-hold summary for the log at the end ("" in other modes).
  [[nodiscard]] std::string breath_hold_summary() const {
    if (gate_mode_ != GateMode::kBreathHold) return {};
    char text[160];
    std::snprintf(text, sizeof text, "breath-hold gating: %u holds settled, last %.1f s, ended holds total %.1f s",
                  breath_holds_, last_hold_s_, total_hold_s_);
    return text;
  }

 private:
  SharedState& state_;
  const PublisherOptions& options_;
  ipc::QosPtr decision_qos_, sample_qos_, status_qos_;
  ipc::Writer<respgate_v1_GatingDecision> decisions_;
  ipc::Writer<respgate_v1_RespiratorySample> samples_;
  ipc::Writer<respgate_v1_DaemonStatus> status_;
  std::string gating_region_, gating_quantity_;  // of the newest pipeline result (commands can change them)
  std::array<respgate_v1_RegionSignal, kMaxRegions> region_storage_{};
  std::vector<std::uint32_t> timings_ns_;
  LatencyWindow latency_;  // capture to written, decisions with a frame, for DaemonStatus
  std::uint64_t decision_seq_ = 0;
  QualificationTracker qualification_;
  FrameResult stale_;  // a decision that waited too long in the result ring, as published
  std::uint64_t last_seq_ = 0;
  std::int64_t last_capture_ns_ = 0;
  std::uint64_t last_received_ = 0;
  std::int64_t last_status_ns_ = 0;
  HoldMask last_logged_reasons_ = 0;
  bool first_ = true;
};

}  // namespace

// Sets or clears bits of the reasons processing adds to its decisions.
void set_external_hold(SharedState& state, HoldMask bits, bool on) {
  if (on)
    state.external_holds.fetch_or(bits, std::memory_order_relaxed);
  else
    state.external_holds.fetch_and(~bits, std::memory_order_relaxed);
}

void run_publisher(std::stop_token stop, ipc::Participant& participant, ResultRing& results, TimingRing& timings,
                   SharedState& state, PublisherHealth& health, const PublisherOptions& options) {
  name_this_thread("rg-publish");
  Publisher pub(participant, state, options);
  std::unique_ptr<DuplicateWatch> duplicates;
  if (options.watch_duplicates)
    duplicates = std::make_unique<DuplicateWatch>(participant, options.room_id, options.duplicate_release_ns);
  HealthReport report(state, options.supervisor);
  constexpr LateMask kRealtimeThreads = late_bit(WatchedThread::kAcquisition) | late_bit(WatchedThread::kProcessing);
  std::int64_t next_status_ns = monotonic_ns();
  std::int64_t last_watchdog_hold_ns = 0;
  FrameResult r;
  std::stop_callback wake_on_stop(stop, [&] { state.publisher_wakeup.notify(); });
  while (!stop.stop_requested()) {
    const std::uint32_t seen = state.publisher_wakeup.epoch();  // before the ring is looked at
    std::int64_t now = monotonic_ns();
    state.publisher.beat(now);
    bool took = false;
    while (results.try_pop(r)) {
      pub.publish(r, monotonic_ns());
      health.first_decision.store(true);
      took = true;
    }
    if (took) state.processing_wakeup.notify();  // a replay's processing may wait for room
    now = monotonic_ns();
    const LateMask late = options.supervisor ? options.supervisor->late(now, late_bit(WatchedThread::kPublisher)) : 0;
    set_external_hold(state, kHoldWatchdog, late != 0);
    bool duplicate = false;
    try {
      duplicate = duplicates && duplicates->poll(now);
    } catch (const ipc::DdsError& e) {
      spdlog::error("watching for another daemon's decisions: {}", e.what());
    }
    set_external_hold(state, kHoldDuplicateDaemon, duplicate);
    report.update(now, late, duplicate, duplicates ? duplicates->other_participant() : std::string());
    // A stuck real-time thread may leave processing without decisions: hold from here too.
    if ((late & kRealtimeThreads) != 0 && now - last_watchdog_hold_ns >= options.frame_period_ns) {
      pub.publish_hold(kHoldWatchdog | state.external_holds.load(std::memory_order_relaxed), now);
      last_watchdog_hold_ns = now;
    }
    pub.collect_timings(timings);
    if (now >= next_status_ns) {
      pub.publish_status(now, report.degraded() ? "degraded" : "running");
      next_status_ns += options.status_period_ns;
      if (next_status_ns < now) next_status_ns = now + options.status_period_ns;
    }
    // Until the next decision, a frame period at most: supervision, the watchdog's own holds
    // and the status go on while no decision comes.
    state.publisher_wakeup.wait_for(seen, std::clamp<std::int64_t>(next_status_ns - now, 0, options.frame_period_ns));
  }
  // Processing has stopped by now (the daemon stops the loops in the order of the data): the
  // decisions it made before are published (and recorded) too, so that every counter adds
  // up; then the last word of this daemon: an explicit HOLD, so the LINAC need not wait for
  // a deadline.
  while (results.try_pop(r)) pub.publish(r, monotonic_ns());
  pub.publish_hold(kHoldShuttingDown | kHoldNotArmed, monotonic_ns());
  pub.publish_status(monotonic_ns(), "stopping");
  if (const std::string summary = pub.breath_hold_summary(); !summary.empty()) spdlog::info("{}", summary);
}

}  // namespace respgate
