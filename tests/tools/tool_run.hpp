#pragma once
// What the tool tests share: the build's programs, scratch files, and running a command line
// with its output captured.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace respgate::test {

inline std::string binary_dir() {
  const char* d = std::getenv("RESPGATE_BINARY_DIR");
  return d ? d : ".";
}
inline std::string temp_path(const std::string& name) {
  return "/tmp/respgate-test-" + std::to_string(getpid()) + "-" + name;
}
inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
// Runs a command line, its stdout and stderr into output; returns the exit status.
inline int run(const std::string& command, std::string& output) {
  const std::string out = temp_path("command.out");
  const int status = std::system((command + " >" + out + " 2>&1").c_str());
  output = read_bytes(out);
  std::remove(out.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
inline std::string calibrate_path() { return binary_dir() + "/daemon/respgate-calibrate/respgate-calibrate"; }

}  // namespace respgate::test
