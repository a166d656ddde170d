// respgatectl export SESSION -o OUT [--format csv|vxp] [--patient-id ID]
// Exports the signals and beam states of a session file for analysis elsewhere: a CSV with
// one row per decision (export_csv.hpp), or a VXP file as Varian RPM writes its motion data
// (export_vxp.hpp). Columns, units and what each format approximates: docs/export.md. Damage
// in the file is reported on stderr with its byte offsets and left out. No DDS, no daemon.
// Exit codes: 0 written, 1 the file cannot be read or OUT cannot be written, 2 the session
// cannot be exported in this format (the message says why).
#include "command.hpp"
#include "export_csv.hpp"
#include "export_vxp.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

namespace respgate::ctl {

namespace {

constexpr int kExitWritten = 0;
constexpr int kExitUnreadable = 1;
constexpr int kExitNotExportable = 2;

struct ExportOptions {
  std::string session;
  std::string output;
  std::string format = "csv";
  VxpOptions vxp;
};

int run_export(const ExportOptions& o) {
  ExportTable table;
  try {
    table = read_export_table(o.session);
  } catch (const std::exception& e) {
    std::cerr << "respgatectl export: " << e.what() << '\n';
    return kExitUnreadable;
  }
  for (const recording::ReadIssue& issue : table.issues)
    std::cerr << o.session << ": byte " << issue.offset << ": " << issue.message << '\n';
  for (const std::string& note : table.notes) std::cerr << o.session << ": " << note << '\n';
  if (table.rows.empty()) {
    std::cerr << "respgatectl export: " << o.session << ": no SIGNALS records (was it recorded by respgated?)\n";
    return kExitNotExportable;
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> out(std::fopen(o.output.c_str(), "w"), std::fclose);
  if (!out) {
    std::cerr << "respgatectl export: cannot write \"" << o.output << "\"\n";
    return kExitUnreadable;
  }
  std::string error;
  bool written = false;
  if (o.format == "vxp") {
    written = write_export_vxp(out.get(), table, o.vxp, error);
  } else {
    written = write_export_csv(out.get(), table);
    if (!written) error = "write failed";
  }
  if (!written) {
    std::cerr << "respgatectl export: " << o.output << ": " << error << '\n';
    out.reset();
    std::remove(o.output.c_str());  // no half-written export left behind
    return error == "write failed" ? kExitUnreadable : kExitNotExportable;
  }
  std::fprintf(stderr, "exported %zu decisions of %s to %s (%s)\n", table.rows.size(), o.session.c_str(),
               o.output.c_str(), o.format.c_str());
  return kExitWritten;
}

}  // namespace

Command add_export_command(CLI::App& parent) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* app = parent.add_subcommand("export", "Export a session file's signals and beam states (CSV or VXP)");
  app->add_option("session", options->session, "Session file (.rgrec)")->required()->check(CLI::ExistingFile);
  app->add_option("-o,--output", options->output, "File to write")->required();
  app->add_option("--format", options->format,
                  "csv: every decision, docs/export.md's columns; vxp: Varian RPM's layout")
      ->check(CLI::IsMember({"csv", "vxp"}))
      ->capture_default_str();
  app->add_option("--patient-id", options->vxp.patient_id, "VXP header's Patient_ID")->capture_default_str();
  app->footer("Exit codes: 0 written, 1 unreadable session or unwritable output, 2 not exportable in this format.");
  return {app, [options](const GlobalOptions&) { return run_export(*options); }};
}

}  // namespace respgate::ctl
