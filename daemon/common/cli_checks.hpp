#pragma once
// CLI11 checks shared by every respgate tool.
//
// Finite: refuses NaN and infinities ("nan", "inf", "1e999", ...) for a numeric option. Every
// numeric option of every tool carries it: CLI11 converts "nan" and "inf" to a double without
// complaint. Text that is no number at all is left to the option's own conversion, which
// refuses it with CLI11's message.
//
// InRange, Positive, NonNegative: instead of CLI11's Range, PositiveNumber and
// NonNegativeNumber, whose messages print their bounds with std::to_string (a double's largest
// value is 309 digits long) and which let NaN through. Ours read
// "--domain: 400 is out of range 0..230" (CLI11 puts the option's name in front).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>

namespace respgate::cli {

// The number text starts with; nullopt when it starts with none (the conversion refuses it).
inline std::optional<double> leading_number(const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  if (end == begin) return std::nullopt;
  return v;
}

// A bound as it is written in the source: "0.01", "5000", "230".
inline std::string show_bound(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

inline const CLI::Validator Finite(
    [](std::string& text) -> std::string {
      const std::optional<double> v = leading_number(text);
      if (v && !std::isfinite(*v)) return "must be a finite number, got " + text;
      return {};
    },
    "FINITE");

// lo <= value <= hi; NaN is out of every range.
inline CLI::Validator InRange(double lo, double hi) {
  const std::string range = show_bound(lo) + ".." + show_bound(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const std::optional<double> v = leading_number(text);
        if (!v || (*v >= lo && *v <= hi)) return {};
        return text + " is out of range " + range;
      },
      range);
}

inline const CLI::Validator Positive(
    [](std::string& text) -> std::string {
      const std::optional<double> v = leading_number(text);
      if (!v || *v > 0.0) return {};
      return text + " is out of range: must be greater than 0";
    },
    "POSITIVE");

inline const CLI::Validator NonNegative(
    [](std::string& text) -> std::string {
      const std::optional<double> v = leading_number(text);
      if (!v || *v >= 0.0) return {};
      return text + " is out of range: must be 0 or greater";
    },
    "NONNEGATIVE");

}  // namespace respgate::cli
