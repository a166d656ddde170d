#include "session_files.hpp"

#include <limits>

#include <nlohmann/json.hpp>

namespace respgate::test {

SignalRecord parse_signal_record(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  SignalRecord s;
  s.seq = j.at("seq").get<std::uint64_t>();
  s.has_frame = j.at("has_frame").get<bool>();
  s.beam_enable = j.at("beam_enable").get<bool>();
  s.hold_reasons = j.at("hold_reasons").get<std::uint32_t>();
  const auto& g = j.at("gating_signal");
  s.gating_signal = g.is_null() ? std::numeric_limits<double>::quiet_NaN() : g.get<double>();  // NaN is written as null
  s.gate_mode = j.value("gate_mode", "");
  s.breath_hold_state = j.value("breath_hold_state", "");
  s.hold_time_s = j.value("hold_time_s", 0.0);
  s.hold_time_left_s = j.value("hold_time_left_s", 0.0);
  s.breath_holds = j.value("breath_holds", 0u);
  const auto number = [&](const char* key) {
    const auto it = j.find(key);
    return it == j.end() || it->is_null() ? std::numeric_limits<double>::quiet_NaN() : it->get<double>();
  };
  s.window_lower = number("window_lower");
  s.window_upper = number("window_upper");
  return s;
}

EventRecord parse_event_record(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  EventRecord e;
  e.kind = j.value("kind", "");
  e.json = std::string(text);
  for (const auto& [key, value] : j.items())
    if (value.is_number_unsigned()) e.counters[key] = value.get<std::uint64_t>();
  return e;
}

SessionContents read_session(const std::string& path) {
  SessionContents c;
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  recording::MemoryByteSource source(bytes);
  recording::RecordingReader reader(source);
  c.opened = reader.open();
  c.error = reader.error();
  if (!c.opened) return c;
  c.header = reader.header();
  recording::RecordView r;
  while (reader.next(r)) {
    const auto type = static_cast<recording::RecordType>(r.type);
    if (type == recording::RecordType::kSignals) c.signals.push_back(parse_signal_record(recording::payload_text(r)));
    if (type == recording::RecordType::kEvent) c.events.push_back(parse_event_record(recording::payload_text(r)));
    if (type == recording::RecordType::kFrame) ++c.frames;
    if (type == recording::RecordType::kTruth) ++c.truths;
  }
  c.issues = reader.issues();
  return c;
}

}  // namespace respgate::test
