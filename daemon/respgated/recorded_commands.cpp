#include "daemon/respgated/recorded_commands.hpp"

#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/pipeline/pipeline.hpp"
#include "core/recording/recording_reader.hpp"
#include "drivers/replay/file_byte_source.hpp"

namespace respgate {

namespace {

// One accepted command event; false with why when it cannot be re-applied.
bool parse_command(const nlohmann::json& j, const std::vector<std::string>& region_names, ScheduledCommand& out,
                   std::string& why) {
  if (!j.value("accepted", false)) return false;  // refused: it changed nothing
  const auto seq = j.find("before_seq");
  if (seq == j.end() || !seq->is_number_unsigned()) {
    why = "no frame followed it";
    return false;
  }
  out.before_seq = seq->get<std::uint64_t>();
  GateCommand& c = out.command;
  if (!command_kind_from_name(j.value("command", std::string()), c.kind)) {
    why = "unknown command \"" + j.value("command", std::string()) + "\"";
    return false;
  }
  c.lower = j.value("lower", 0.0);
  c.upper = j.value("upper", 0.0);
  if (c.kind == CommandKind::kSetSurrogate) {
    const std::string region = j.value("region", std::string());
    c.region_index = -1;
    for (std::size_t i = 0; i < region_names.size(); ++i)
      if (region_names[i] == region) c.region_index = static_cast<int>(i);
    if (c.region_index < 0) {
      why = "region \"" + region + "\" is not one of this configuration's regions";
      return false;
    }
    c.quantity =
        j.value("quantity", std::string()) == "volume_ml" ? GatingQuantity::kVolume : GatingQuantity::kDisplacement;
  }
  const std::string issuer = j.value("issuer", std::string());
  for (std::size_t i = 0; i + 1 < kIssuerCapacity && i < issuer.size(); ++i) c.issuer[i] = issuer[i];
  c.command_id = j.value("command_id", std::uint64_t{0});
  return true;
}

}  // namespace

RecordedCommands read_recorded_commands(const std::string& path, const std::vector<std::string>& region_names) {
  FileByteSource file(path);
  recording::RecordingReader reader(file);
  if (!reader.open()) throw std::runtime_error(path + ": " + reader.error());
  reader.set_issue_handler([](const recording::ReadIssue&) {});  // the frame source reports them
  RecordedCommands out;
  recording::RecordView record;
  while (reader.next(record)) {
    if (record.type != static_cast<std::uint16_t>(recording::RecordType::kEvent)) continue;
    const nlohmann::json j = nlohmann::json::parse(recording::payload_text(record), nullptr, false);
    if (!j.is_object()) continue;
    const std::string kind = j.value("kind", std::string());
    if (kind == "session_start" && j.contains("armed") && j["armed"].is_boolean()) {
      out.armed_at_start = j["armed"].get<bool>();
    } else if (kind == "command") {
      ScheduledCommand s;
      std::string why;
      if (parse_command(j, region_names, s, why))
        out.commands.push_back(s);
      else if (!why.empty())
        out.problems.push_back("command " + std::to_string(j.value("command_id", std::uint64_t{0})) + " at byte " +
                               std::to_string(record.offset) + " not re-applied: " + why);
    }
  }
  return out;
}

std::size_t apply_recorded_commands(const std::vector<ScheduledCommand>& commands, std::size_t& next, std::uint64_t seq,
                                    Pipeline& pipeline, std::atomic<bool>& armed) {
  std::size_t applied = 0;
  for (; next < commands.size() && commands[next].before_seq <= seq; ++next, ++applied)
    static_cast<void>(change_gate(pipeline, armed, commands[next].command));
  return applied;
}

}  // namespace respgate
