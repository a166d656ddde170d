#pragma once
// CLI11 checks shared by every respgate tool.
//
// Finite: refuses NaN and infinities ("nan", "inf", "1e999", ...) for a numeric option. Every
// numeric option of every tool carries it: CLI11 converts "nan" and "inf" to a double without
// complaint, and its Range and NonNegativeNumber checks let NaN through (every comparison
// with NaN is false). Text that is no number at all is left to the option's own conversion,
// which refuses it with CLI11's message.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdlib>
#include <string>

namespace respgate::cli {

inline const CLI::Validator Finite(
    [](std::string& text) -> std::string {
      const char* begin = text.c_str();
      char* end = nullptr;
      const double v = std::strtod(begin, &end);
      if (end == begin) return {};  // not a number: the conversion refuses it
      if (!std::isfinite(v)) return "must be a finite number, got " + text;
      return {};
    },
    "FINITE");

}  // namespace respgate::cli
