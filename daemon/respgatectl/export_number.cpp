#include "export_number.hpp"

#include <charconv>
#include <cmath>

namespace respgate::ctl {

void append_number(std::string& line, double value) {
  if (std::isnan(value)) return;
  char text[32];
  const auto r = std::to_chars(text, text + sizeof text, value);
  line.append(text, r.ptr);
}

void append_fixed(std::string& line, double value, int decimals) {
  if (std::isnan(value)) return;
  char text[64];
  const auto r = std::to_chars(text, text + sizeof text, value, std::chars_format::fixed, decimals);
  line.append(text, r.ptr);
}

}  // namespace respgate::ctl
