#pragma once
// `respgatectl export --format csv`: one row per decision, columns and units in docs/export.md.
#include <cstdio>

#include "export_rows.hpp"

namespace respgate::ctl {

// Writes the table's rows to out (header line first); false when a write failed.
bool write_export_csv(std::FILE* out, const ExportTable& table);

}  // namespace respgate::ctl
