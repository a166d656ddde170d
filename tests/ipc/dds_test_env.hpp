#pragma once
// Test helpers for DDS on loopback.
//
// Isolation: every test case uses its own domain id (kDomain... below), and the whole test
// process gets a discovery tag of its own (appended to CYCLONEDDS_URI before the first
// participant), so neither parallel test processes nor earlier cases can match our readers.
// Loopback: CTest sets CYCLONEDDS_URI to config/cyclonedds-loopback.xml; when the binary is
// run by hand without it, the same file is used (DDS must never leave loopback).
#include <dds/dds.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

namespace respgate::ipc::test {

inline void use_isolated_loopback() {
  static const bool done = [] {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    std::string config = (uri != nullptr && *uri != '\0') ? uri : RESPGATE_TEST_LOOPBACK_URI;
    config += ",<Discovery><Tag>test_ipc_" + std::to_string(::getpid()) + "</Tag></Discovery>";
    ::setenv("CYCLONEDDS_URI", config.c_str(), 1);
    return true;
  }();
  static_cast<void>(done);
}

// One domain per test case (0..230 are valid with Cyclone's default port mapping).
enum : dds_domainid_t {
  kDomainSampleRoundTrip = 181,
  kDomainDecisionRoundTrip,
  kDomainStatusRoundTrip,
  kDomainTwoRooms,
  kDomainLateJoiner,
  kDomainLivelinessLost,
  kDomainLivelinessAsserted,
  kDomainCleanDelete,
  kDomainMonitorReader,
  kDomainCtlStatus,
  kDomainCtlMonitor,
  kDomainRoomIsolation,
  kDomainUnsecuredState,
};

// Runs a shell command line, returns its stdout and its exit status.
struct CommandResult {
  std::string output;
  int exit_code = -1;
};
inline CommandResult run_command(const std::string& command_line) {
  CommandResult result;
  FILE* pipe = ::popen(command_line.c_str(), "r");
  if (pipe == nullptr) return result;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) result.output.append(buf, n);
  const int status = ::pclose(pipe);
  if (status != -1 && WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  return result;
}

// Polls pred every 5 ms until it holds or timeout passes; returns whether it held.
template <class Pred>
bool eventually(Pred&& pred, std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (pred()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace respgate::ipc::test
