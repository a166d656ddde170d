#include "drivers/sim/breathing_trace_file.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace respgate {
namespace {

struct RawTrace {
  std::vector<double> t_s, value_mm;
};

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error("breathing trace " + path.string() + ": " + what);
}

double parse_number(const std::filesystem::path& path, std::string s, std::size_t line) {
  std::replace(s.begin(), s.end(), ',', '.');
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0) fail(path, "line " + std::to_string(line) + ": not a number: \"" + s + "\"");
  return x;
}

// Variance about the moving mean of +-5 s: breathing motion, not slow drift.
double breathing_variance(const std::vector<double>& t_s, const std::vector<double>& v) {
  constexpr double kHalfWindow_s = 5.0;
  std::vector<double> prefix(v.size() + 1, 0.0);
  for (std::size_t i = 0; i < v.size(); ++i) prefix[i + 1] = prefix[i] + v[i];
  double sum = 0.0;
  std::size_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    while (t_s[lo] < t_s[i] - kHalfWindow_s) ++lo;
    while (hi < v.size() && t_s[hi] <= t_s[i] + kHalfWindow_s) ++hi;
    const double mean = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
    sum += (v[i] - mean) * (v[i] - mean);
  }
  return sum;
}

// Inhale up: the median (the exhale dwell) nearer the minimum than the maximum.
void orient_exhale_down(std::vector<double>& v) {
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  if (median - sorted.front() > sorted.back() - median)
    for (double& x : v) x = -x;
}

RawTrace read_marker_csv(const std::filesystem::path& path, std::istream& in) {
  std::string line;
  std::getline(in, line);
  if (line.find("Timestamp") == std::string::npos) fail(path, "no \"Frame\";\"Timestamp\";\"x\";\"y\";\"z\" header");
  RawTrace raw;
  std::vector<double> axis[3];
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::istringstream fields(line);
    std::string f[5];
    for (auto& x : f) std::getline(fields, x, ';');
    if (f[4].empty()) fail(path, "line " + std::to_string(n) + ": fewer than 5 fields");
    const double t_s = parse_number(path, f[1], n) * 1e-3;
    if (!raw.t_s.empty() && t_s <= raw.t_s.back()) continue;
    raw.t_s.push_back(t_s);
    for (int a = 0; a < 3; ++a) axis[a].push_back(parse_number(path, f[2 + a], n));
  }
  if (raw.t_s.size() < 2) fail(path, "fewer than two samples");
  int best = 0;
  for (int a = 1; a < 3; ++a)
    if (breathing_variance(raw.t_s, axis[a]) > breathing_variance(raw.t_s, axis[best])) best = a;
  raw.value_mm = axis[best];
  orient_exhale_down(raw.value_mm);
  return raw;
}

RawTrace read_vxp(const std::filesystem::path& path, std::istream& in) {
  RawTrace raw;
  std::string line;
  bool data = false;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "[Data]") {
      data = true;
      continue;
    }
    if (!data || line.empty()) continue;
    std::istringstream fields(line);
    std::string amplitude_cm, phase, timestamp_ms;
    std::getline(fields, amplitude_cm, ',');
    std::getline(fields, phase, ',');
    std::getline(fields, timestamp_ms, ',');
    if (timestamp_ms.empty()) fail(path, "line " + std::to_string(n) + ": fewer than 3 fields");
    const double t_s = parse_number(path, timestamp_ms, n) * 1e-3;
    if (!raw.t_s.empty() && t_s <= raw.t_s.back()) continue;
    raw.t_s.push_back(t_s);
    raw.value_mm.push_back(parse_number(path, amplitude_cm, n) * 10.0);
  }
  if (!data) fail(path, "no [Data] section");
  if (raw.t_s.size() < 2) fail(path, "fewer than two samples");
  orient_exhale_down(raw.value_mm);
  return raw;
}

}  // namespace

BreathingWaveform read_breathing_trace(const std::filesystem::path& path, double sample_period_s) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open");
  const std::string ext = path.extension().string();
  RawTrace raw;
  if (ext == ".csv")
    raw = read_marker_csv(path, in);
  else if (ext == ".vxp")
    raw = read_vxp(path, in);
  else
    fail(path, "unknown extension \"" + ext + "\" (expected .csv or .vxp)");
  try {
    return resample_waveform(raw.t_s, raw.value_mm, sample_period_s);
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
}

}  // namespace respgate
