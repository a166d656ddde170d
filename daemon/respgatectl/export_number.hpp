#pragma once
// Numbers as the exports write them: the shortest text that reads back to the same double
// (std::to_chars), or a fixed number of decimals; NaN (JSON null, unknown) as an empty cell.
#include <string>

namespace respgate::ctl {

void append_number(std::string& line, double value);
void append_fixed(std::string& line, double value, int decimals);

}  // namespace respgate::ctl
