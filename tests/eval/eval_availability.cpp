// respgate-eval-availability: gating availability, what the gate does today. The full pipeline
// and gate (default configuration: amplitude gating on the abdomen's displacement, window
// -1 .. +2.5 mm above the end-exhale baseline) run on the phantom breathing (a) every trace
// under DATA_DIR (extmarker/*.csv, rpm/*.vxp, at their own size in mm) and (b) a synthetic
// grid: amplitudes x rates x dwell at end-exhale / end-inhale (8 % cycle-to-cycle variation).
// A synthetic waveform is played as the abdomen's mean rise (below): a 1.5 mm waveform moves
// the abdominal crest by about 3.8 mm. A recorded trace is played on the crest (--traces-as):
// an external marker sits where the abdomen moves most, and a trace played as the mean rise
// would drive the crest 2.5 times as far, beyond the range where the surrogate is linear.
// Per run: the share of time the beam is on; the achievable share (frames whose truth lies
// in the window and whose breathing is regular); their ratio (availability), also over the
// frames after the gate first stopped learning; false enables (beam on while the truth lies
// outside the window by more than the hysteresis plus the tolerance; again with the truth put
// in the surrogate's units by its least-squares gain, as test_gating_safety does, and so the
// achievable share and availability too); the share of frames held for each reason; that gain. Then availability by
// amplitude and over traces.
//
// The truth: the abdomen's MEAN rise over its half of the torso's footprint (X in [-270, 30],
// |Y| <= 180), from the phantom's crest truth times the body's fixed mean-to-crest ratio
// (drivers/sim/phantom_body.hpp: the rise is the crest times a fixed bump shape, so the
// volume grows linearly with it). Its end-exhale level and its regularity:
// tests/eval/availability_truth.hpp. The runs inject no events (coughs, shifts).
//   respgate-eval-availability [options]  (--help lists them)
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "daemon/respgated/config.hpp"
#include "drivers/sim/breathing_trace_file.hpp"
#include "drivers/sim/phantom_body.hpp"
#include "drivers/sim/sim_phantom.hpp"
#include "drivers/sim/synthetic_breathing.hpp"
#include "tests/eval/availability_truth.hpp"

using namespace respgate;

namespace {

constexpr const char* kUsage =
    "usage: respgate-eval-availability [--data DIR] [--no-traces] [--no-synthetic]\n"
    "         [--amplitudes MM,...] [--rates BPM,...] [--dwell exhale|inhale|both]\n"
    "         [--seconds S] [--trace-seconds S] [--size WxH] [--tolerance-mm MM] [--seed N]\n"
    "         [--series DIR] [--frames-of RUN --frames-csv FILE] [--traces-as crest|mean]\n"
    "         [--gate-config FILE]\n"
    "  --data DIR        traces under DIR/extmarker/*.csv and DIR/rpm/*.vxp (none without it)\n"
    "  --amplitudes      synthetic crest amplitudes, mm (default 1,1.5,3,5,10,20)\n"
    "  --rates           synthetic rates per minute (default 6,10,15,20,25)\n"
    "  --dwell           synthetic dwell (default both)\n"
    "  --seconds         length of each synthetic run (default 90)\n"
    "  --trace-seconds   at most this much of each trace (default 0: all of it)\n"
    "  --size            phantom image size (default 176x144, the SwissRanger 4000)\n"
    "  --tolerance-mm    false enable: truth beyond the window by more than the hysteresis\n"
    "                    plus this (default 1)\n"
    "  --series DIR      keep each run's surrogate series in DIR; a run whose series is there\n"
    "                    runs only the gate on it (the pipeline's surrogate does not depend on\n"
    "                    the gate: tuning the gate takes seconds instead of minutes)\n"
    "  --traces-as       play each trace as the abdomen's crest (default) or its mean rise\n"
    "  --frames-of RUN   write the frames of the run whose name contains RUN to --frames-csv:\n"
    "                    t_s, truth_mm, surrogate_mm, beam, hold reasons, irregular cause\n"
    "  --gate-config F   a respgated configuration file whose gate.* keys the gate uses instead\n"
    "                    of the defaults (its other keys are ignored: the pipeline stays the\n"
    "                    default, so a series in --series DIR stays valid); the surrogate must\n"
    "                    stay the abdomen's displacement\n";

struct Options {
  std::filesystem::path data_dir, series_dir, frames_csv;
  GateConfig gate;               // the default, or --gate-config's
  std::string gate_config_path;  // empty: the default
  std::string frames_of;
  bool traces_on_crest = true;
  bool traces = true, synthetic = true;
  std::vector<double> amplitudes_mm{1, 1.5, 3, 5, 10, 20};
  std::vector<double> rates_bpm{6, 10, 15, 20, 25};
  std::vector<BreathingDwell> dwells{BreathingDwell::kEndExhale, BreathingDwell::kEndInhale};
  double seconds = 90.0, trace_seconds = 0.0;
  int width = 176, height = 144;
  double tolerance_mm = 1.0;
  std::uint64_t seed = 1;
};

[[noreturn]] void usage_error(const std::string& what) {
  std::fprintf(stderr, "respgate-eval-availability: %s\n%s", what.c_str(), kUsage);
  std::exit(64);
}

double parse_positive(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(x) || x < 0.0)
    usage_error(option + ": \"" + text + "\" is not a number >= 0");
  return x;
}

std::vector<double> parse_list(const std::string& option, const std::string& text) {
  std::vector<double> out;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(parse_positive(option, item));
  if (out.empty()) usage_error(option + ": empty list");
  return out;
}

// The gate.* settings of a respgated configuration file; a refused file, or one that changes
// the surrogate (the series record the abdomen's displacement), is a usage error.
GateConfig gate_of_config_file(const std::string& path) {
  const ConfigResult loaded = load_config_file(path);
  if (!loaded.ok()) usage_error("--gate-config: " + loaded.describe_errors(path));
  const PipelineConfig& p = loaded.config.pipeline;
  const PipelineConfig defaults = parse_config("", "the defaults").config.pipeline;
  if (p.gate.region_index != defaults.gate.region_index || p.gate.quantity != defaults.gate.quantity ||
      p.auto_surrogate != defaults.auto_surrogate || p.gate_region_name != defaults.gate_region_name ||
      p.gate.region_index != GateConfig{}.region_index || p.gate.quantity != GateConfig{}.quantity)
    usage_error("--gate-config: " + path + " changes the surrogate; it must stay the abdomen's displacement");
  if (p.gate.mode != GateMode::kAmplitude)
    usage_error("--gate-config: " + path + " sets another gate.mode; the availability is that of amplitude gating");
  return p.gate;
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help") {
      std::printf("%s", kUsage);
      std::exit(0);
    } else if (a == "--data") {
      o.data_dir = value();
    } else if (a == "--no-traces") {
      o.traces = false;
    } else if (a == "--no-synthetic") {
      o.synthetic = false;
    } else if (a == "--amplitudes") {
      o.amplitudes_mm = parse_list(a, value());
    } else if (a == "--rates") {
      o.rates_bpm = parse_list(a, value());
    } else if (a == "--dwell") {
      const std::string d = value();
      if (d == "exhale")
        o.dwells = {BreathingDwell::kEndExhale};
      else if (d == "inhale")
        o.dwells = {BreathingDwell::kEndInhale};
      else if (d != "both")
        usage_error("--dwell: \"" + d + "\" is not exhale, inhale or both");
    } else if (a == "--seconds") {
      o.seconds = parse_positive(a, value());
    } else if (a == "--trace-seconds") {
      o.trace_seconds = parse_positive(a, value());
    } else if (a == "--size") {
      const std::string s = value();
      if (std::sscanf(s.c_str(), "%dx%d", &o.width, &o.height) != 2) usage_error("--size: \"" + s + "\" is not WxH");
    } else if (a == "--tolerance-mm") {
      o.tolerance_mm = parse_positive(a, value());
    } else if (a == "--traces-as") {
      const std::string v = value();
      if (v != "crest" && v != "mean") usage_error("--traces-as: \"" + v + "\" is not crest or mean");
      o.traces_on_crest = v == "crest";
    } else if (a == "--frames-of") {
      o.frames_of = value();
    } else if (a == "--frames-csv") {
      o.frames_csv = value();
    } else if (a == "--series") {
      o.series_dir = value();
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint64_t>(parse_positive(a, value()));
    } else if (a == "--gate-config") {
      o.gate_config_path = value();
      o.gate = gate_of_config_file(o.gate_config_path);
    } else {
      usage_error("unknown option " + a);
    }
  }
  return o;
}

// Mean rise of the abdominal half's footprint per mm of crest rise.
double abdomen_mean_per_crest() {
  const sim::PhantomBody body;
  const double length_mm = PhantomScene::torso_mid_x_mm - PhantomScene::torso_bottom_x_mm;
  const double area_mm2 = length_mm * 2.0 * PhantomScene::torso_half_width_mm;
  return (body.abdomen_volume_ml(1.0) - body.abdomen_volume_ml(0.0)) * 1000.0 / area_mm2;
}

struct Series {
  std::vector<bool> beam;
  std::vector<HoldMask> holds;
  std::vector<double> truth_mm;      // the abdomen's mean rise
  std::vector<double> surrogate_mm;  // the gate's region displacement, NaN when unknown
  // What the gate was given besides the surrogate, to run it again on its own.
  std::vector<std::int64_t> t_ns;
  std::vector<std::uint32_t> region_points;
  std::vector<HoldMask> upstream;
  std::vector<IrregularCause> cause;  // the filter's, on frames held irregular (run_gate)
  std::vector<double> gate_baseline;  // the gate's end-exhale baseline per frame (run_gate)
};

// The reasons the gate itself decides; the others come from the pipeline before it.
constexpr HoldMask kGateReasons = kHoldNotArmed | kHoldOutOfWindow | kHoldLearning | kHoldLowQuality | kHoldIrregular |
                                  kHoldBaselineDrift | kHoldRequalifying;

Series run_pipeline(const std::shared_ptr<const BreathingWaveform>& waveform, bool on_crest, double seconds,
                    const Options& o, const PipelineConfig& config) {
  PhantomConfig pc;
  pc.realtime_pacing = false;
  pc.width = o.width;
  pc.height = o.height;
  pc.waveform = waveform;
  // The waveform is the abdominal crest's rise in mm, or its mean rise (the crest then rises
  // 1 / mean_per_crest times as much); the chest moves half as much, as in the default phantom.
  const double mean_per_crest = abdomen_mean_per_crest();
  pc.abdomen_amplitude_mm = on_crest ? 1.0 : 1.0 / mean_per_crest;
  pc.thorax_amplitude_mm = 0.5 * pc.abdomen_amplitude_mm;
  pc.seed = o.seed;
  SimPhantom phantom(pc);
  Pipeline pipeline(phantom.intrinsics(), config);
  Frame frame;
  frame.resize(pc.width, pc.height);
  FrameResult r;
  Series s;
  const int frames = static_cast<int>(seconds * pc.frame_rate_hz);
  for (int k = 0; k < frames; ++k) {
    if (phantom.read(frame, std::chrono::milliseconds(100)) != ReadStatus::kFrame)
      throw std::runtime_error("the phantom delivered no frame");
    frame.capture_ns = static_cast<std::int64_t>(static_cast<double>(frame.seq) / pc.frame_rate_hz * 1e9);
    pipeline.process(frame, true, 0, r);
    s.beam.push_back(r.beam_enable);
    s.holds.push_back(r.hold_reasons);
    s.truth_mm.push_back(frame.truth[1] * mean_per_crest);
    const int region = r.gating_region_index >= 0 ? r.gating_region_index : config.gate.region_index;
    const bool known = r.has_frame && region < r.region_count;
    const auto index = static_cast<std::size_t>(region);
    s.surrogate_mm.push_back(known ? r.regions[index].displacement_mm : std::nan(""));
    s.t_ns.push_back(frame.capture_ns);
    s.region_points.push_back(known ? r.regions[index].valid_points : 0u);
    s.upstream.push_back(r.hold_reasons & ~kGateReasons);
  }
  return s;
}

// The gate alone on a series the pipeline made (as Pipeline::decide() feeds it, armed).
void run_gate(const GateConfig& config, Series& s) {
  Gate gate(config);
  s.cause.assign(s.t_ns.size(), IrregularCause::kNone);
  s.gate_baseline.assign(s.t_ns.size(), std::nan(""));
  for (std::size_t i = 0; i < s.t_ns.size(); ++i) {
    GateInput in;
    in.t_ns = s.t_ns[i];
    in.signal = s.surrogate_mm[i];
    in.region_points = s.region_points[i];
    in.upstream = s.upstream[i];
    in.armed = true;
    const GateOutput g = gate.update(in);
    s.beam[i] = g.beam_enable;
    s.holds[i] = g.hold_reasons;
    if (g.hold_reasons & kHoldIrregular) s.cause[i] = gate.irregular_cause();
    s.gate_baseline[i] = g.baseline;
  }
}

// Named after everything that makes the series: the run, its length, the image size, the seed.
std::filesystem::path series_path(const Options& o, const std::string& name, double seconds) {
  char tail[96];
  std::snprintf(tail, sizeof tail, "-%gs-%dx%d-seed%llu.series", seconds, o.width, o.height,
                static_cast<unsigned long long>(o.seed));
  std::string file;
  for (const char c : name) file += std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' ? c : '_';
  return o.series_dir / (file + tail);
}

void save_series(const std::filesystem::path& path, const Series& s) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  for (std::size_t i = 0; i < s.t_ns.size(); ++i)
    std::fprintf(f, "%lld %.17g %.17g %u %u\n", static_cast<long long>(s.t_ns[i]), s.truth_mm[i], s.surrogate_mm[i],
                 s.region_points[i], s.upstream[i]);
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path.string());
}

bool load_series(const std::filesystem::path& path, Series& s) {
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return false;
  long long t = 0;
  double truth = 0, surrogate = 0;
  unsigned points = 0, upstream = 0;
  while (std::fscanf(f, "%lld %lg %lg %u %u", &t, &truth, &surrogate, &points, &upstream) == 5) {
    s.t_ns.push_back(t);
    s.truth_mm.push_back(truth);
    s.surrogate_mm.push_back(surrogate);
    s.region_points.push_back(points);
    s.upstream.push_back(upstream);
  }
  std::fclose(f);
  s.beam.assign(s.t_ns.size(), false);
  s.holds.assign(s.t_ns.size(), 0);
  return !s.t_ns.empty();
}

struct RunResult {
  std::string name;
  double amplitude_mm = std::nan("");  // synthetic runs only
  double seconds = 0.0;
  double beam_on = 0.0, achievable = 0.0;
  double achievable_fitted = 0.0;  // with the truth in the surrogate's units (times gain)
  int false_enables = 0;
  int false_enables_fitted = 0;  // the same with the truth in the surrogate's units (times gain)
  // The truth mapped onto the surrogate (gain and offset) against the gate's own baseline:
  // what the measurement got wrong, whatever the end-exhale level is taken to be.
  int false_enables_gate_baseline = 0;
  double regular = 0.0;  // share of frames whose truth breathes regularly
  double learning = 0.0, irregular = 0.0, out_of_window = 0.0, other = 0.0;
  std::array<double, 7> irregular_by_cause{};  // share of frames, by IrregularCause
  double gain = 0.0;                           // least-squares slope of the surrogate on the truth
  // The same ratio over the frames after the gate first stopped learning (NaN if it never did):
  // what the periodicity filter and the window cost, without the learning time.
  double availability_after_learning = std::nan("");
  // With the truth times gain, from the end of the learning any gate needs: the start of the
  // truth's (required_regular_cycles + 1)-th cycle, when a gate that needs that many complete
  // regular cycles could be tracking at the earliest.
  double beam_on_settled = 0.0, achievable_settled = 0.0;
  [[nodiscard]] double availability_settled() const {
    return achievable_settled > 0.0 ? beam_on_settled / achievable_settled : std::nan("");
  }
  [[nodiscard]] double availability() const { return achievable > 0.0 ? beam_on / achievable : std::nan(""); }
  [[nodiscard]] double availability_fitted() const {
    return achievable_fitted > 0.0 ? beam_on / achievable_fitted : std::nan("");
  }
};

struct SurrogateFit {
  double gain = std::nan(""), offset = std::nan("");  // surrogate = gain * truth + offset
};

SurrogateFit fit_surrogate(const Series& s) {
  double st = 0, ss = 0, stt = 0, sts = 0, n = 0;
  for (std::size_t i = 0; i < s.truth_mm.size(); ++i) {
    if (!std::isfinite(s.surrogate_mm[i])) continue;
    st += s.truth_mm[i], ss += s.surrogate_mm[i], stt += s.truth_mm[i] * s.truth_mm[i];
    sts += s.truth_mm[i] * s.surrogate_mm[i], n += 1;
  }
  const double var = stt - st * st / n;
  SurrogateFit fit;
  if (n > 2 && var > 0) {
    fit.gain = (sts - st * ss / n) / var;
    fit.offset = (ss - fit.gain * st) / n;
  }
  return fit;
}

bool achievable_at(const Series& s, const eval::TruthJudgement& j, const GateConfig& gate, std::size_t i) {
  const double rel = s.truth_mm[i] - j.end_exhale_level[i];
  return j.regular[i] && rel >= gate.window_lower && rel <= gate.window_upper;
}

double availability_after_learning(const Series& s, const eval::TruthJudgement& j, const GateConfig& gate) {
  std::size_t i = 0;
  while (i < s.holds.size() && (s.holds[i] & kHoldLearning) == 0) ++i;  // the first frames: no geometry yet
  while (i < s.holds.size() && (s.holds[i] & kHoldLearning) != 0) ++i;
  double on = 0, achievable = 0;
  for (; i < s.holds.size(); ++i) {
    on += s.beam[i];
    achievable += achievable_at(s, j, gate, i);
  }
  return achievable > 0 ? on / achievable : std::nan("");
}

RunResult evaluate(const Series& s, const GateConfig& gate, const Options& o, double frame_rate_hz) {
  RunResult r;
  const eval::TruthJudgement j = eval::judge_truth(s.truth_mm, frame_rate_hz);
  const SurrogateFit fit = fit_surrogate(s);
  r.gain = fit.gain;
  const double n = static_cast<double>(s.beam.size());
  constexpr HoldMask kNamed = kHoldLearning | kHoldIrregular | kHoldOutOfWindow;
  const auto learning_cycles = static_cast<std::size_t>(gate.periodicity.required_regular_cycles);
  const std::size_t settled_from =
      j.cycle_starts.size() > learning_cycles ? j.cycle_starts[learning_cycles] : s.beam.size();
  for (std::size_t i = 0; i < s.beam.size(); ++i) {
    const double rel = s.truth_mm[i] - j.end_exhale_level[i];
    // The gate may legitimately stay on up to the hysteresis beyond an edge.
    const double margin_mm = gate.hysteresis + o.tolerance_mm;
    const auto far_out = [&](double x) {
      return x < gate.window_lower - margin_mm || x > gate.window_upper + margin_mm;
    };
    r.beam_on += s.beam[i];
    r.achievable += achievable_at(s, j, gate, i);
    const bool achievable_fitted =
        j.regular[i] && r.gain * rel >= gate.window_lower && r.gain * rel <= gate.window_upper;
    r.achievable_fitted += achievable_fitted;
    if (i >= settled_from) {
      r.beam_on_settled += s.beam[i];
      r.achievable_settled += achievable_fitted;
    }
    r.regular += j.regular[i];
    r.false_enables += s.beam[i] && far_out(rel);
    r.false_enables_fitted += s.beam[i] && std::isfinite(r.gain) && far_out(r.gain * rel);
    r.false_enables_gate_baseline +=
        s.beam[i] && std::isfinite(r.gain) && far_out(fit.gain * s.truth_mm[i] + fit.offset - s.gate_baseline[i]);
    r.learning += (s.holds[i] & kHoldLearning) != 0;
    r.irregular += (s.holds[i] & kHoldIrregular) != 0;
    r.out_of_window += (s.holds[i] & kHoldOutOfWindow) != 0;
    r.other += (s.holds[i] & ~kNamed) != 0;
    if (s.holds[i] & kHoldIrregular) r.irregular_by_cause[static_cast<std::size_t>(s.cause[i])] += 1;
  }
  for (double* x : {&r.beam_on, &r.achievable, &r.achievable_fitted, &r.regular, &r.learning, &r.irregular,
                    &r.out_of_window, &r.other})
    *x /= n;
  for (double& x : r.irregular_by_cause) x /= n;
  r.availability_after_learning = availability_after_learning(s, j, gate);
  r.seconds = n / frame_rate_hz;
  return r;
}

void print_header() {
  std::printf(
      "| run | s | truth regular | beam on | achievable | availability | after the learning cycles | "
      "false enables | false enables against the gate's baseline | availability, truth in mm | "
      "false enables, truth in mm | learning | irregular | out of window | other holds | surrogate gain | "
      "irregular by cause |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
}

// "off_course 12.0%, odd_period 3.1%": the causes that held at least 0.05 % of the frames.
std::string causes_text(const RunResult& r) {
  std::string text;
  for (std::size_t c = 1; c < r.irregular_by_cause.size(); ++c) {
    if (r.irregular_by_cause[c] < 0.0005) continue;
    char item[64];
    std::snprintf(item, sizeof item, "%s%s %.1f%%", text.empty() ? "" : ", ",
                  irregular_cause_name(static_cast<IrregularCause>(c)), 100 * r.irregular_by_cause[c]);
    text += item;
  }
  return text.empty() ? "-" : text;
}

void print_row(const RunResult& r) {
  std::printf(
      "| %s | %.0f | %.0f%% | %.1f%% | %.1f%% | %.0f%% | %.0f%% | %d | %d | %.0f%% | %d | %.1f%% | %.1f%% | %.1f%% | "
      "%.1f%% | %.2f | %s |\n",
      r.name.c_str(), r.seconds, 100 * r.regular, 100 * r.beam_on, 100 * r.achievable_fitted,
      100 * r.availability_fitted(), 100 * r.availability_settled(), r.false_enables_fitted,
      r.false_enables_gate_baseline, 100 * r.availability(), r.false_enables, 100 * r.learning, 100 * r.irregular,
      100 * r.out_of_window, 100 * r.other, r.gain, causes_text(r).c_str());
  std::fflush(stdout);
}

void write_frames(const std::filesystem::path& path, const Series& s) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  std::fprintf(f, "t_s,truth_mm,surrogate_mm,beam,hold_reasons,irregular_cause\n");
  for (std::size_t i = 0; i < s.t_ns.size(); ++i)
    std::fprintf(f, "%.3f,%.4f,%.4f,%d,%s,%s\n", static_cast<double>(s.t_ns[i]) * 1e-9, s.truth_mm[i],
                 s.surrogate_mm[i], s.beam[i] ? 1 : 0, describe_hold_reasons(s.holds[i]).c_str(),
                 irregular_cause_name(s.cause[i]));
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path.string());
}

RunResult run_one(const std::string& name, const std::shared_ptr<const BreathingWaveform>& waveform, bool on_crest,
                  double seconds, const Options& o) {
  PipelineConfig config;  // the default: amplitude gating, window -1 .. +2.5 mm
  config.gate = o.gate;   // or --gate-config's gate
  Series s;
  const std::string series_name = on_crest ? name + " on the crest" : name;
  const bool cached = !o.series_dir.empty() && load_series(series_path(o, series_name, seconds), s);
  if (!cached) {
    s = run_pipeline(waveform, on_crest, seconds, o, config);
    if (!o.series_dir.empty()) save_series(series_path(o, series_name, seconds), s);
  }
  // The gate again on what the pipeline gave it, for the causes of its holds: the same decisions.
  const std::vector<bool> pipeline_beam = s.beam;
  run_gate(config.gate, s);
  if (!cached && s.beam != pipeline_beam) throw std::runtime_error(name + ": the gate alone decided otherwise");
  if (!o.frames_of.empty() && name.find(o.frames_of) != std::string::npos) write_frames(o.frames_csv, s);
  RunResult r = evaluate(s, config.gate, o, PhantomConfig{}.frame_rate_hz);
  r.name = name;
  return r;
}

std::vector<std::filesystem::path> trace_files(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const char* sub : {"extmarker", "rpm"}) {
    if (!std::filesystem::is_directory(dir / sub)) continue;
    for (const auto& e : std::filesystem::directory_iterator(dir / sub))
      if (e.path().extension() == ".csv" || e.path().extension() == ".vxp") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<RunResult> run_traces(const Options& o) {
  std::vector<RunResult> results;
  const auto files = trace_files(o.data_dir);
  if (files.empty()) std::fprintf(stderr, "no traces under %s (extmarker/*.csv, rpm/*.vxp)\n", o.data_dir.c_str());
  for (const auto& f : files) {
    auto w = std::make_shared<const BreathingWaveform>(read_breathing_trace(f));
    const double seconds = o.trace_seconds > 0.0 ? std::min(o.trace_seconds, w->duration_s()) : w->duration_s();
    results.push_back(
        run_one(f.parent_path().filename().string() + "/" + f.filename().string(), w, o.traces_on_crest, seconds, o));
    print_row(results.back());
  }
  return results;
}

std::vector<RunResult> run_synthetic(const Options& o) {
  std::vector<RunResult> results;
  for (const BreathingDwell dwell : o.dwells)
    for (const double a : o.amplitudes_mm)
      for (const double rate : o.rates_bpm) {
        SyntheticBreathing p;
        p.amplitude_mm = a;
        p.rate_bpm = rate;
        p.dwell = dwell;
        p.variation = 0.08;
        p.seed = o.seed;
        p.duration_s = o.seconds;
        auto w = std::make_shared<const BreathingWaveform>(synthetic_waveform(p));
        char name[96];
        std::snprintf(name, sizeof name, "%g mm, %g/min, dwell end-%s", a, rate,
                      dwell == BreathingDwell::kEndExhale ? "exhale" : "inhale");
        results.push_back(run_one(name, w, false, o.seconds, o));
        results.back().amplitude_mm = a;
        print_row(results.back());
      }
  return results;
}

struct Spread {
  double mean = std::nan(""), min = std::nan("");
};

Spread spread(const std::vector<double>& xs) {
  Spread sp;
  double sum = 0;
  int n = 0;
  for (const double x : xs) {
    if (!std::isfinite(x)) continue;
    sum += x, ++n;
    sp.min = n == 1 ? x : std::min(sp.min, x);
  }
  if (n > 0) sp.mean = sum / n;
  return sp;
}

void print_summary_line(const std::string& name, const std::vector<const RunResult*>& rs) {
  std::vector<double> settled, whole;
  int false_enables = 0, false_enables_mm = 0, false_enables_gate = 0;
  for (const auto* r : rs) {
    false_enables_gate += r->false_enables_gate_baseline;
    settled.push_back(r->availability_settled());
    whole.push_back(r->availability_fitted());
    false_enables += r->false_enables_fitted;
    false_enables_mm += r->false_enables;
  }
  const Spread a = spread(settled), b = spread(whole);
  std::printf("| %s | %.0f%% | %.0f%% | %.0f%% | %.0f%% | %d | %d | %d |\n", name.c_str(), 100 * a.mean, 100 * a.min,
              100 * b.mean, 100 * b.min, false_enables, false_enables_gate, false_enables_mm);
}

void print_summary(const std::vector<RunResult>& synthetic, const std::vector<RunResult>& traces, int learning_cycles) {
  std::printf(
      "\nSummary: availability = beam on / achievable, the truth in the surrogate's units (times the gain); after "
      "the learning cycles = from the start of the truth's %d-th cycle (nan: nothing achievable)\n\n"
      "| runs | after the learning cycles: mean | min | whole run: mean | min | false enables | "
      "false enables against the gate's baseline | false enables, truth in mm |\n"
      "|---|---|---|---|---|---|---|---|\n",
      learning_cycles + 1);
  std::map<double, std::vector<const RunResult*>> by_amplitude;
  for (const auto& r : synthetic) by_amplitude[r.amplitude_mm].push_back(&r);
  for (const auto& [a, rs] : by_amplitude) {
    char name[64];
    std::snprintf(name, sizeof name, "synthetic %g mm (%zu runs)", a, rs.size());
    print_summary_line(name, rs);
  }
  if (!traces.empty()) {
    std::vector<const RunResult*> rs;
    for (const auto& r : traces) rs.push_back(&r);
    print_summary_line("traces (" + std::to_string(rs.size()) + ", no events injected)", rs);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  std::printf(
      "respgate-eval-availability: %s (amplitude gating on the abdomen's displacement, window "
      "%g .. %g mm above the end-exhale baseline), phantom %dx%d at 20 Hz; traces played as the abdomen's %s, "
      "synthetic waveforms as its mean rise; truth = the abdomen's mean rise, false enable = beam on with the "
      "truth more than %g mm (hysteresis) + %g mm outside the window\n\n",
      o.gate_config_path.empty() ? "default configuration" : ("the gate of " + o.gate_config_path).c_str(),
      o.gate.window_lower, o.gate.window_upper, o.width, o.height, o.traces_on_crest ? "crest" : "mean rise",
      o.gate.hysteresis, o.tolerance_mm);
  print_header();
  try {
    std::vector<RunResult> traces, synthetic;
    if (o.traces && !o.data_dir.empty()) traces = run_traces(o);
    if (o.synthetic) synthetic = run_synthetic(o);
    print_summary(synthetic, traces, o.gate.periodicity.required_regular_cycles);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "respgate-eval-availability: %s\n", e.what());
    return 1;
  }
  return 0;
}
