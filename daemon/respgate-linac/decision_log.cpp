#include "decision_log.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace respgate {

namespace {

// The writer wakes with every entry; this bounds how long a quiet log waits for its stop.
constexpr std::int64_t kIdleWaitNs = 200'000'000;

void write_line(std::FILE* file, const DecisionLogEntry& e) {
  std::fprintf(file, "%lld %llu %llu %llu %lld %lld %d %u %llu %lld %d\n", static_cast<long long>(e.received_ns),
               static_cast<unsigned long long>(e.writer), static_cast<unsigned long long>(e.decision_seq),
               static_cast<unsigned long long>(e.frame_seq), static_cast<long long>(e.capture_ns),
               static_cast<long long>(e.decision_ns), e.beam_enable ? 1 : 0, static_cast<unsigned>(e.hold_reasons),
               static_cast<unsigned long long>(e.qualified_since_seq),
               static_cast<long long>(e.age_at_receipt_ns / 1000), e.accepted ? 1 : 0);
}

}  // namespace

DecisionLog::DecisionLog(const std::string& path) : file_(std::fopen(path.c_str(), "a")) {
  if (file_ == nullptr) throw std::runtime_error("cannot open the decision log " + path + ": " + std::strerror(errno));
  std::fprintf(file_, "%s\n", kColumns);
  std::fflush(file_);
  writer_ = std::jthread([this](std::stop_token stop) { write_until_stopped(stop); });
}

DecisionLog::~DecisionLog() {
  writer_.request_stop();
  wakeup_.notify();
  writer_.join();
  std::fclose(file_);
}

void DecisionLog::record(const DecisionLogEntry& entry) {
  if (ring_.try_push(entry))
    wakeup_.notify();
  else
    dropped_.fetch_add(1, std::memory_order_relaxed);
}

void DecisionLog::write_until_stopped(std::stop_token stop) {
  while (!stop.stop_requested()) {
    const std::uint32_t seen = wakeup_.epoch();
    write_pending();
    wakeup_.wait_for(seen, kIdleWaitNs);
  }
  write_pending();
}

void DecisionLog::write_pending() {
  DecisionLogEntry entry;
  bool wrote = false;
  while (ring_.try_pop(entry)) {
    write_line(file_, entry);
    wrote = true;
  }
  const std::uint64_t dropped = dropped_.load(std::memory_order_relaxed);
  if (dropped != dropped_written_) {
    std::fprintf(file_, "# %llu entries dropped so far (the writer fell behind)\n",
                 static_cast<unsigned long long>(dropped));
    dropped_written_ = dropped;
    wrote = true;
  }
  if (wrote) std::fflush(file_);
}

}  // namespace respgate
