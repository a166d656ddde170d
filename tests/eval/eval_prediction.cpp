// respgate-eval-prediction: the gate's latency compensation (core/gating/signal_predictor.hpp) on
// real breathing traces and on the phantom. For horizons of 100, 200 and 300 ms it prints the
// RMS error of the predicted surrogate against what the trace really did, beside the error of
// using the newest sample unchanged (no compensation).
//   respgate-eval-prediction [DATA_DIR]
// Traces under DATA_DIR (not part of the repository): Varian RPM traces (rpm/*.vxp, 25 Hz, cm)
// and external-marker recordings (extmarker/*.csv, about 10 Hz, mm; the axis with the most
// motion), resampled to 20 Hz. Without DATA_DIR only the phantom is evaluated.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/gating/signal_predictor.hpp"
#include "drivers/sim/sim_phantom.hpp"

using namespace respgate;

namespace {

struct Trace {
  std::string name;
  std::vector<double> t_s, value_mm;
};

double parse_decimal(std::string s) {
  std::replace(s.begin(), s.end(), ',', '.');
  return std::stod(s);
}

bool load_vxp(const std::filesystem::path& path, Trace& out) {
  std::ifstream in(path);
  std::string line;
  bool data = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "[Data]") {
      data = true;
      continue;
    }
    if (!data || line.empty()) continue;
    std::istringstream fields(line);
    std::string amplitude, phase, timestamp;
    std::getline(fields, amplitude, ',');
    std::getline(fields, phase, ',');
    std::getline(fields, timestamp, ',');
    out.t_s.push_back(std::stod(timestamp) * 1e-3);
    out.value_mm.push_back(std::stod(amplitude) * 10.0);  // cm -> mm
  }
  out.name = path.filename().string();
  return out.t_s.size() > 100;
}

bool load_marker_csv(const std::filesystem::path& path, Trace& out) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> axis[3];
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string f[5];
    for (auto& x : f) std::getline(fields, x, ';');
    if (f[4].empty()) continue;
    const double t_s = parse_decimal(f[1]) * 1e-3;
    if (!out.t_s.empty() && t_s <= out.t_s.back()) continue;  // some files end with a stray row at t = 0
    out.t_s.push_back(t_s);
    for (int a = 0; a < 3; ++a) axis[a].push_back(parse_decimal(f[2 + a]));
  }
  // The breathing axis: the one that moves most.
  int best = 0;
  double best_var = -1;
  for (int a = 0; a < 3; ++a) {
    double m = 0, v = 0;
    for (double x : axis[a]) m += x;
    m /= static_cast<double>(axis[a].size());
    for (double x : axis[a]) v += (x - m) * (x - m);
    if (v > best_var) best_var = v, best = a;
  }
  out.value_mm = axis[best];
  out.name = path.filename().string();
  return out.t_s.size() > 100;
}

double interpolate(const Trace& tr, double t) {
  const auto it = std::lower_bound(tr.t_s.begin(), tr.t_s.end(), t);
  if (it == tr.t_s.begin()) return tr.value_mm.front();
  if (it == tr.t_s.end()) return tr.value_mm.back();
  const auto i = static_cast<std::size_t>(it - tr.t_s.begin());
  const double w = (t - tr.t_s[i - 1]) / (tr.t_s[i] - tr.t_s[i - 1]);
  return tr.value_mm[i - 1] + w * (tr.value_mm[i] - tr.value_mm[i - 1]);
}

void evaluate(const Trace& tr) {
  std::printf("| %s | %.0f s |", tr.name.c_str(), tr.t_s.back() - tr.t_s.front());
  for (const double h : {0.1, 0.2, 0.3}) {
    SignalPredictor predictor;
    double err_p = 0, err_n = 0;
    int n = 0;
    const double dt = 0.05;
    for (double t = tr.t_s.front(); t + h <= tr.t_s.back(); t += dt) {
      const auto t_ns = static_cast<std::int64_t>(t * 1e9);
      const double v = interpolate(tr, t);
      predictor.add(t_ns, v);
      if (t - tr.t_s.front() < 1.0) continue;  // warm-up: the slope window
      const double future = interpolate(tr, t + h);
      const double p = predictor.predict(h);
      err_p += (p - future) * (p - future);
      err_n += (v - future) * (v - future);
      ++n;
    }
    std::printf(" %.2f / %.2f |", std::sqrt(err_p / n), std::sqrt(err_n / n));
  }
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path dir = argc > 1 ? argv[1] : "";
  std::printf("Prediction error, RMS in mm: predicted / newest sample unchanged\n\n");
  std::printf("| trace | length | 100 ms | 200 ms | 300 ms |\n|---|---|---|---|---|\n");
  {
    PhantomConfig pc;
    pc.realtime_pacing = false;
    pc.cycle_variation = 0.1;
    SimPhantom phantom(pc);
    Frame f;
    f.resize(pc.width, pc.height);
    Trace tr;
    tr.name = "phantom abdomen truth (10% cycle variation)";
    for (int k = 0; k < 20 * 120; ++k) {
      if (phantom.read(f, std::chrono::milliseconds(10)) != ReadStatus::kFrame) break;
      tr.t_s.push_back(static_cast<double>(f.seq) / pc.frame_rate_hz);
      tr.value_mm.push_back(f.truth[1]);
    }
    evaluate(tr);
  }
  if (dir.empty()) {
    std::fprintf(stderr, "no DATA_DIR given: the phantom only (DATA_DIR holds rpm/*.vxp and extmarker/*.csv traces)\n");
    return 0;
  }
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(dir / "rpm"))
    for (const auto& e : std::filesystem::directory_iterator(dir / "rpm"))
      if (e.path().extension() == ".vxp") files.push_back(e.path());
  if (std::filesystem::is_directory(dir / "extmarker"))
    for (const auto& e : std::filesystem::directory_iterator(dir / "extmarker"))
      if (e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) std::fprintf(stderr, "no traces under %s\n", dir.c_str());
  for (const auto& f : files) {
    Trace tr;
    const bool ok = f.extension() == ".vxp" ? load_vxp(f, tr) : load_marker_csv(f, tr);
    if (ok) evaluate(tr);
  }
  return 0;
}
