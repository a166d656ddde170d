// respgatectl monitor [--duration S] [--interval-ms N] [--json]: live view of one room.
// Shows the gate (BEAM ON / HOLD and why), the gating signal against its window, per region
// displacement and volume, breathing rate, decision rate and latency, and daemon status.
// On a terminal the view is redrawn in place; otherwise one plain line per interval (logs);
// --json: one JSON object per line per interval, flushed (fields: docs/tools.md).
// Exit status: 0 fresh decisions of the room were seen, 2 none (no daemon answered).
//
// The view is fail-safe like everything else: a decision that is stale (received, or made,
// more than 3 decision periods ago) is shown as HOLD, whatever it said. "Made" uses the
// decision's wall-clock time, so that the transient-local last decision of a daemon that has
// gone silent (hung, still on the bus) is shown as stale and not counted as seen.
// Latency (receive time - capture_ns) compares CLOCK_MONOTONIC values: meaningful only on the
// daemon's host.
#include "command.hpp"
#include "dds_participant.hpp"
#include "stop_signal.hpp"
#include "text.hpp"

#include "core/gating/hold_reasons.hpp"
#include "daemon/common/exit_codes.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "json_output.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace respgate::ctl {

namespace {

using namespace std::chrono_literals;

constexpr int64_t kNsPerMs = 1'000'000;
constexpr int64_t kNsPerS = 1'000'000'000;
// Longest a single DDS wait may take: bounds the reaction to Ctrl-C and to the draw timer.
constexpr auto kMaxWait = 20ms;
// A decision is stale after this many decision periods without a newer one...
constexpr int64_t kStalePeriods = 3;
// ...and, while the rate is not known yet, after this long.
constexpr int64_t kStaleUnknownRate_ns = 1 * kNsPerS;

struct MonitorOptions {
  double duration_s = 0.0;  // 0: until Ctrl-C / SIGTERM
  int interval_ms = 500;
  bool json = false;
};

struct RegionRow {
  std::string name;
  float displacement_mm;
  float volume_ml;
  uint32_t valid_points;
  float fit_residual_mm;
};

struct LatestSample {
  uint64_t frame_seq;
  float breathing_rate_bpm;
  std::vector<RegionRow> regions;
  float alpha;                 // abdominal share of the breathing energy (NaN: unknown)
  std::string breathing_type;  // "unknown", "chest", "abdominal"
};

// Everything the view shows, updated from the three readers.
struct MonitorState {
  std::optional<respgate_v1_GatingDecision> decision;
  int64_t decision_received_ns = 0;
  uint64_t decisions_seen = 0;  // fresh on arrival
  uint64_t old_decisions = 0;   // already stale on arrival (a silent daemon's last decision)

  // Per draw interval: latency = receive time - capture time (same host, CLOCK_MONOTONIC).
  uint64_t interval_decisions = 0;
  double interval_latency_sum_ms = 0.0;
  double interval_latency_max_ms = 0.0;

  // Decision rate from the daemon's own decision_seq and decision_ns between two draws, so
  // that neither reception jitter nor decisions replaced in our keep-last-1 reader distort it.
  std::optional<std::pair<uint64_t, int64_t>> rate_anchor;  // (decision_seq, decision_ns)
  double decision_rate_hz = 0.0;

  std::optional<LatestSample> sample;
  std::optional<respgate_v1_DaemonStatus> status;
  std::set<std::string> other_rooms;  // helps when the room id is mistyped
  dds_liveliness_changed_status_t liveliness{};
};

int64_t wall_clock_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

// Age of the newest decision: since we received it, or since it was made, whichever is older.
int64_t decision_age_ns(const MonitorState& st, int64_t now_ns) {
  return std::max(now_ns - st.decision_received_ns, wall_clock_now_ns() - st.decision->decision_utc_ns);
}

void on_decision(MonitorState& st, const respgate_v1_GatingDecision& d) {
  const int64_t now_ns = monotonic_now_ns();
  st.decision = d;
  st.decision_received_ns = now_ns;
  if (wall_clock_now_ns() - d.decision_utc_ns > kStaleUnknownRate_ns) {
    ++st.old_decisions;
    return;
  }
  if (!st.rate_anchor) st.rate_anchor = {{d.decision_seq, d.decision_ns}};
  ++st.decisions_seen;
  ++st.interval_decisions;
  const double latency_ms = static_cast<double>(now_ns - d.capture_ns) / 1e6;
  st.interval_latency_sum_ms += latency_ms;
  st.interval_latency_max_ms = std::max(st.interval_latency_max_ms, latency_ms);
}

void on_sample(MonitorState& st, const respgate_v1_RespiratorySample& s) {
  LatestSample latest{s.frame_seq, s.breathing_rate_bpm, {}, s.alpha, std::string(ipc::bounded_view(s.breathing_type))};
  for (uint32_t i = 0; i < s.regions._length; ++i) {
    const respgate_v1_RegionSignal& r = s.regions._buffer[i];
    latest.regions.push_back(
        {std::string(ipc::bounded_view(r.name)), r.displacement_mm, r.volume_ml, r.valid_points, r.fit_residual_mm});
  }
  st.sample = std::move(latest);
}

// Called once per draw. A restarted daemon (decision_seq going back) yields no rate for one
// interval, then the new anchor applies.
void update_rate(MonitorState& st) {
  if (!st.decision) return;
  const std::pair<uint64_t, int64_t> now{st.decision->decision_seq, st.decision->decision_ns};
  if (st.rate_anchor && now.second > st.rate_anchor->second && now.first > st.rate_anchor->first) {
    st.decision_rate_hz = static_cast<double>(now.first - st.rate_anchor->first) * static_cast<double>(kNsPerS) /
                          static_cast<double>(now.second - st.rate_anchor->second);
  }
  st.rate_anchor = now;
}

int64_t stale_after_ns(const MonitorState& st) {
  if (st.decision_rate_hz <= 0.0) return kStaleUnknownRate_ns;
  return static_cast<int64_t>(static_cast<double>(kStalePeriods * kNsPerS) / st.decision_rate_hz);
}

std::string wall_clock_now() { return format_utc(wall_clock_now_ns()); }

// The gate as shown: BEAM ON only for a fresh, positive, consistent decision.
struct GateView {
  bool beam_on;
  std::string text;
};

GateView gate_view(const MonitorState& st, int64_t age_ns) {
  const respgate_v1_GatingDecision& d = *st.decision;
  if (age_ns > stale_after_ns(st)) {
    return {false, strf("HOLD (stale: no decision for %.1f s)", static_cast<double>(age_ns) / 1e9)};
  }
  if (d.beam_enable && d.hold_reasons == 0) return {true, "BEAM ON"};
  if (d.beam_enable) {
    return {false, "HOLD (inconsistent decision: beam_enable with " + describe_hold_reasons(d.hold_reasons) + ")"};
  }
  return {false, "HOLD: " + describe_hold_reasons(d.hold_reasons)};
}

const char* window_position(const respgate_v1_GatingDecision& d) {
  if (d.gating_signal < d.window_lower) return "below window";
  if (d.gating_signal > d.window_upper) return "above window";
  return "inside window";
}

bool breath_hold_mode(const respgate_v1_GatingDecision& d) { return ipc::bounded_view(d.gate_mode) == "breath_hold"; }

// The coaching a patient display shows in breath-hold mode: state, level against the band,
// time in the hold and time left.
std::string breath_hold_text(const respgate_v1_GatingDecision& d) {
  std::string text = strf(
      "%s, level %+.2f in band [%+.2f, %+.2f]", std::string(ipc::bounded_view(d.breath_hold_state)).c_str(),
      static_cast<double>(d.gating_signal), static_cast<double>(d.window_lower), static_cast<double>(d.window_upper));
  if (d.breath_holding)
    text +=
        strf(", hold %.1f s, %.1f s left", static_cast<double>(d.hold_time_s), static_cast<double>(d.hold_time_left_s));
  text += strf(", %u holds (last %.1f s)", d.breath_holds, static_cast<double>(d.last_hold_s));
  if (d.breath_hold_reference_pending) text += ", waiting for the reference hold";
  return text;
}

std::string no_daemon_line(const MonitorState& st, const GlobalOptions& g, int64_t waited_ns) {
  std::string line =
      strf("no daemon seen for room %s (waiting %.1f s)", g.room.c_str(), static_cast<double>(waited_ns) / 1e9);
  if (!st.other_rooms.empty()) {
    line += "; rooms seen:";
    for (const auto& room : st.other_rooms) line += " " + room;
  }
  return line;
}

std::string rate_text(const MonitorState& st) {
  if (st.decision_rate_hz <= 0.0) return "rate -";
  return strf("%.1f Hz", st.decision_rate_hz);
}

std::string latency_text(const MonitorState& st) {
  if (st.interval_decisions == 0) return "latency -";
  return strf("latency %.1f ms (max %.1f)", st.interval_latency_sum_ms / static_cast<double>(st.interval_decisions),
              st.interval_latency_max_ms);
}

std::string status_text(const respgate_v1_DaemonStatus& s) {
  return strf("frames dropped %llu, samples dropped %llu, processing p50 %.1f ms max %.1f ms",
              static_cast<unsigned long long>(s.frames_dropped), static_cast<unsigned long long>(s.samples_dropped),
              static_cast<double>(s.processing_p50_us) / 1e3, static_cast<double>(s.processing_max_us) / 1e3);
}

// ---- terminal view: several lines, redrawn in place ----

std::vector<std::string> terminal_lines(const MonitorState& st, const GlobalOptions& g, int64_t now_ns,
                                        int64_t started_ns) {
  std::vector<std::string> lines;
  lines.push_back(
      strf("respgatectl monitor: room %s   %s   (Ctrl-C to quit)", g.room.c_str(), wall_clock_now().c_str()));
  if (!st.decision) {
    lines.push_back(no_daemon_line(st, g, now_ns - started_ns));
    return lines;
  }
  const respgate_v1_GatingDecision& d = *st.decision;
  const GateView gate = gate_view(st, decision_age_ns(st, now_ns));
  lines.push_back(strf("gate        %s%s\x1b[0m", gate.beam_on ? "\x1b[1;32m" : "\x1b[1;31m", gate.text.c_str()));
  lines.push_back(strf("gating      %s %s %+.2f, window [%+.2f, %+.2f]: %s",
                       std::string(ipc::bounded_view(d.gating_region)).c_str(),
                       std::string(ipc::bounded_view(d.gating_quantity)).c_str(), static_cast<double>(d.gating_signal),
                       static_cast<double>(d.window_lower), static_cast<double>(d.window_upper), window_position(d)));
  if (breath_hold_mode(d)) lines.push_back("breath hold " + breath_hold_text(d));
  lines.push_back(strf("decisions   %s, %s, seq %llu, frame %llu", rate_text(st).c_str(), latency_text(st).c_str(),
                       static_cast<unsigned long long>(d.decision_seq), static_cast<unsigned long long>(d.frame_seq)));
  lines.push_back(strf("writers     %d alive, %d not alive (decision topic, all rooms)", st.liveliness.alive_count,
                       st.liveliness.not_alive_count));
  if (st.sample) {
    lines.push_back(strf("breathing   %.1f /min (frame %llu), type %s (alpha %.2f)",
                         static_cast<double>(st.sample->breathing_rate_bpm),
                         static_cast<unsigned long long>(st.sample->frame_seq), st.sample->breathing_type.c_str(),
                         static_cast<double>(st.sample->alpha)));
    lines.push_back(
        strf("  %-20s %16s %10s %8s %12s", "region", "displacement_mm", "volume_ml", "points", "residual_mm"));
    for (const RegionRow& r : st.sample->regions) {
      lines.push_back(strf("  %-20s %+16.2f %10.1f %8u %12.2f", r.name.c_str(), static_cast<double>(r.displacement_mm),
                           static_cast<double>(r.volume_ml), r.valid_points, static_cast<double>(r.fit_residual_mm)));
    }
  } else {
    lines.push_back("breathing   (no respiratory samples)");
  }
  if (st.status) {
    const respgate_v1_DaemonStatus& s = *st.status;
    lines.push_back(strf("daemon      %s, %s, %.1f Hz, %s", std::string(ipc::bounded_view(s.state)).c_str(),
                         s.armed ? "armed" : "not armed", s.frame_rate_hz,
                         std::string(ipc::bounded_view(s.source)).c_str()));
    lines.push_back("            " + status_text(s));
  } else {
    lines.push_back("daemon      (no status yet)");
  }
  return lines;
}

// Redraws over the previous view: cursor up, each line cleared, rest of screen cleared.
void draw_terminal(const std::vector<std::string>& lines, std::size_t& previous_lines) {
  std::string out;
  if (previous_lines > 0) out += strf("\x1b[%zuF", previous_lines);
  for (const auto& line : lines) out += line + "\x1b[K\n";
  out += "\x1b[J";
  std::fputs(out.c_str(), stdout);
  std::fflush(stdout);
  previous_lines = lines.size();
}

// ---- plain view: one line per interval ----

std::string plain_line(const MonitorState& st, const GlobalOptions& g, int64_t now_ns, int64_t started_ns) {
  std::string line = wall_clock_now() + " ";
  if (!st.decision) return line + no_daemon_line(st, g, now_ns - started_ns);
  const respgate_v1_GatingDecision& d = *st.decision;
  const GateView gate = gate_view(st, decision_age_ns(st, now_ns));
  line += strf("room %s %s | %s/%s %+.2f window [%+.2f,%+.2f] | %s %s", g.room.c_str(), gate.text.c_str(),
               std::string(ipc::bounded_view(d.gating_region)).c_str(),
               std::string(ipc::bounded_view(d.gating_quantity)).c_str(), static_cast<double>(d.gating_signal),
               static_cast<double>(d.window_lower), static_cast<double>(d.window_upper), rate_text(st).c_str(),
               latency_text(st).c_str());
  if (breath_hold_mode(d)) line += " | breath hold " + breath_hold_text(d);
  if (st.sample) {
    line += strf(" | %.1f /min", static_cast<double>(st.sample->breathing_rate_bpm));
    for (const RegionRow& r : st.sample->regions) {
      line += strf(" %s %+.2f mm %.1f ml", r.name.c_str(), static_cast<double>(r.displacement_mm),
                   static_cast<double>(r.volume_ml));
    }
  }
  if (st.status) line += " | " + status_text(*st.status);
  return line;
}

// ---- JSON view: one object per line per interval ----

nlohmann::json decision_json(const MonitorState& st, int64_t now_ns) {
  const respgate_v1_GatingDecision& d = *st.decision;
  const int64_t age_ns = decision_age_ns(st, now_ns);
  const GateView gate = gate_view(st, age_ns);
  nlohmann::json j = {
      {"beam_on", gate.beam_on},
      {"gate", gate.text},
      {"stale", age_ns > stale_after_ns(st)},
      {"age_ns", age_ns},
      {"beam_enable", d.beam_enable},
      {"hold_reasons", hold_reasons_json(d.hold_reasons)},
      {"hold_reasons_mask", d.hold_reasons},
      {"decision_seq", d.decision_seq},
      {"frame_seq", d.frame_seq},
      {"gating_region", std::string(ipc::bounded_view(d.gating_region))},
      {"gating_quantity", std::string(ipc::bounded_view(d.gating_quantity))},
      {"gating_signal", d.gating_signal},
      {"window_lower", d.window_lower},
      {"window_upper", d.window_upper},
      {"window_position", window_position(d)},
      {"decision_rate_hz", st.decision_rate_hz > 0.0 ? nlohmann::json(st.decision_rate_hz) : nullptr},
      {"latency_mean_ms", st.interval_decisions > 0
                              ? nlohmann::json(st.interval_latency_sum_ms / static_cast<double>(st.interval_decisions))
                              : nullptr},
      {"latency_max_ms", st.interval_decisions > 0 ? nlohmann::json(st.interval_latency_max_ms) : nullptr},
      {"gate_mode", std::string(ipc::bounded_view(d.gate_mode))}};
  if (breath_hold_mode(d))
    j["breath_hold"] = {{"state", std::string(ipc::bounded_view(d.breath_hold_state))},
                        {"holding", d.breath_holding},
                        {"hold_time_s", d.hold_time_s},
                        {"hold_time_left_s", d.hold_time_left_s},
                        {"holds", d.breath_holds},
                        {"last_hold_s", d.last_hold_s},
                        {"reference_pending", d.breath_hold_reference_pending}};
  return j;
}

nlohmann::json breathing_json(const LatestSample& sample) {
  nlohmann::json regions = nlohmann::json::array();
  for (const RegionRow& r : sample.regions)
    regions.push_back({{"name", r.name},
                       {"displacement_mm", r.displacement_mm},
                       {"volume_ml", r.volume_ml},
                       {"valid_points", r.valid_points},
                       {"fit_residual_mm", r.fit_residual_mm}});
  return {{"frame_seq", sample.frame_seq},
          {"breathing_rate_bpm", sample.breathing_rate_bpm},
          {"breathing_type", sample.breathing_type},
          {"alpha", sample.alpha},  // NaN (unknown) is written as null
          {"regions", regions}};
}

std::string json_line(const MonitorState& st, const GlobalOptions& g, int64_t now_ns, int64_t started_ns) {
  nlohmann::json line = {{"time_utc", wall_clock_now()},
                         {"room_id", g.room},
                         {"waited_ns", now_ns - started_ns},
                         {"decision", st.decision ? decision_json(st, now_ns) : nullptr},
                         {"breathing", st.sample ? breathing_json(*st.sample) : nullptr},
                         {"daemon", st.status ? status_json(*st.status) : nullptr},
                         {"writers_alive", st.liveliness.alive_count},
                         {"writers_not_alive", st.liveliness.not_alive_count},
                         {"other_rooms", st.other_rooms}};
  return line.dump();
}

int run_monitor(const MonitorOptions& options, const GlobalOptions& g) {
  install_stop_handlers();
  ipc::Participant participant = open_participant(g);
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, ipc::qos::decision_monitor_reader().get());
  ipc::Reader<respgate_v1_RespiratorySample> samples(participant, ipc::qos::sample_reader().get());
  ipc::Reader<respgate_v1_DaemonStatus> statuses(participant, ipc::qos::status_reader().get());

  MonitorState st;
  const auto ours = [&](std::string_view room) {
    if (room == g.room) return true;
    st.other_rooms.insert(std::string(room));
    return false;
  };

  const bool terminal = isatty(STDOUT_FILENO) == 1;
  const int64_t interval_ns = options.interval_ms * kNsPerMs;
  const int64_t started_ns = monotonic_now_ns();
  const int64_t end_ns =
      options.duration_s > 0.0 ? started_ns + static_cast<int64_t>(options.duration_s * 1e9) : INT64_MAX;
  int64_t next_draw_ns = started_ns + interval_ns;
  std::size_t previous_lines = 0;

  const auto draw = [&](int64_t now_ns) {
    update_rate(st);
    st.liveliness = decisions.liveliness_changed();
    if (options.json) {
      std::printf("%s\n", json_line(st, g, now_ns, started_ns).c_str());
      std::fflush(stdout);
    } else if (terminal) {
      draw_terminal(terminal_lines(st, g, now_ns, started_ns), previous_lines);
    } else {
      std::printf("%s\n", plain_line(st, g, now_ns, started_ns).c_str());
      std::fflush(stdout);
    }
    st.interval_decisions = 0;
    st.interval_latency_sum_ms = 0.0;
    st.interval_latency_max_ms = 0.0;
  };

  for (;;) {
    int64_t now_ns = monotonic_now_ns();
    if (stop_requested() || now_ns >= end_ns) break;
    const int64_t wait_ns =
        std::clamp<int64_t>(std::min(next_draw_ns, end_ns) - now_ns, 0, std::chrono::nanoseconds(kMaxWait).count());
    decisions.take_each(std::chrono::nanoseconds(wait_ns),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
                          if (ours(ipc::bounded_view(d.room_id))) on_decision(st, d);
                        });
    samples.take_each(0ns, [&](const respgate_v1_RespiratorySample& s, const dds_sample_info_t&) {
      if (ours(ipc::bounded_view(s.room_id))) on_sample(st, s);
    });
    statuses.take_each(0ns, [&](const respgate_v1_DaemonStatus& s, const dds_sample_info_t&) {
      if (ours(ipc::bounded_view(s.room_id))) st.status = s;
    });
    now_ns = monotonic_now_ns();
    if (now_ns >= next_draw_ns) {
      draw(now_ns);
      next_draw_ns = std::max(next_draw_ns + interval_ns, now_ns + 1);
    }
  }

  if (st.decisions_seen == 0) {
    std::fprintf(stderr, "respgatectl monitor: no decisions seen for room %s%s\n", g.room.c_str(),
                 st.old_decisions > 0 ? " (only a stale last decision of a silent daemon)" : "");
    return exit_code::kNoAnswer;
  }
  std::fprintf(stderr, "respgatectl monitor: %llu decisions seen for room %s\n",
               static_cast<unsigned long long>(st.decisions_seen), g.room.c_str());
  return exit_code::kSuccess;
}

}  // namespace

Command add_monitor_command(CLI::App& parent) {
  auto options = std::make_shared<MonitorOptions>();
  CLI::App* app = parent.add_subcommand("monitor", "live view of one room (Ctrl-C to end)");
  app->add_option("--duration", options->duration_s, "seconds to run; 0 runs until Ctrl-C")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::NonNegative)
      ->capture_default_str();
  app->add_option("--interval-ms", options->interval_ms, "redraw / print interval")
      ->check(respgate::cli::Finite)
      ->check(respgate::cli::InRange(50, 60'000))
      ->capture_default_str();
  app->add_flag("--json", options->json,
                "one JSON object per line per interval, flushed, instead of the view (fields: docs/tools.md)");
  return {app, [options](const GlobalOptions& globals) { return run_monitor(*options, globals); }};
}

}  // namespace respgate::ctl
