#include "text.hpp"

#include "core/gating/hold_reasons.hpp"

#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <vector>

namespace respgate::ctl {

std::string strf(const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  std::va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, fmt, args);
  va_end(args);
  std::string out;
  if (n > 0) {
    std::vector<char> buf(static_cast<std::size_t>(n) + 1);
    std::vsnprintf(buf.data(), buf.size(), fmt, again);
    out.assign(buf.data(), static_cast<std::size_t>(n));
  }
  va_end(again);
  return out;
}

int64_t monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string format_utc(int64_t utc_ns) {
  const std::time_t secs = static_cast<std::time_t>(utc_ns / 1'000'000'000);
  const int64_t ms = (utc_ns % 1'000'000'000) / 1'000'000;
  std::tm tm{};
  if (utc_ns < 0 || gmtime_r(&secs, &tm) == nullptr) return strf("(invalid: %lld ns)", static_cast<long long>(utc_ns));
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
  return strf("%s.%03lldZ", date, static_cast<long long>(ms));
}

std::string format_hold_reasons(uint32_t mask) { return strf("0x%x (%s)", mask, describe_hold_reasons(mask).c_str()); }

}  // namespace respgate::ctl
