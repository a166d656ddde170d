#pragma once
// Small text helpers shared by the commands (GCC 12 has no <format>).
#include <cstdint>
#include <string>

namespace respgate::ctl {

// printf into a std::string.
std::string strf(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

// CLOCK_MONOTONIC now, in ns: the clock of the daemon's *_ns fields (same host only).
int64_t monotonic_now_ns();

// "2024-05-01T12:00:00.123Z" for wall-clock ns since the Unix epoch.
std::string format_utc(int64_t utc_ns);

// "0x10 (out_of_window)", "0 (none)": hold reason mask, decoded.
std::string format_hold_reasons(uint32_t mask);

}  // namespace respgate::ctl
