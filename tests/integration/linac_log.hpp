#pragma once
// respgate-linac's log, one line per permit transition: `... mono_ns=N permit=ON|OFF ...`.
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace respgate::test {

struct PermitTransition {
  std::int64_t mono_ns;
  bool on;
  std::string line;
};

inline std::vector<PermitTransition> permit_transitions(const std::string& log) {
  std::vector<PermitTransition> out;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    const auto m = line.find("mono_ns="), p = line.find("permit=");
    if (m == std::string::npos || p == std::string::npos) continue;
    out.push_back({std::stoll(line.substr(m + 8)), line.compare(p + 7, 2, "ON") == 0, line});
  }
  return out;
}

}  // namespace respgate::test
