// respgate-sec-probe: one DDS action under the identity of CYCLONEDDS_URI, for the security
// tests. It creates a writer or a reader of one respgate topic in a room's partition (or, for
// a reader, all rooms) and reports what DDS let it do:
//   respgate-sec-probe writer|reader command|disarm|decision|status (--room R | --all-rooms)
//                      [--key-room K] [--wait-ms N]
// A writer writes a sample (room_id K, default R) every 100 ms for --wait-ms; a reader takes.
// Exit: 0 matched (writer) / received data (reader); 4 created but never matched / no data;
// 3 the entity was refused by DDS Security (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
// 5 the participant could not be created; 1 any other error.
// Output (stdout): "created", "refused: ...", "matched", "received N rooms=a,b matched_max=M".
#include "ipc/dds_error.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

#include <chrono>
#include <cstdio>
#include <exception>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

namespace {

using namespace respgate;
using Clock = std::chrono::steady_clock;
constexpr auto kFramePeriod = std::chrono::milliseconds(100);
constexpr int kExitMatched = 0, kExitError = 1, kExitRefused = 3, kExitUnmatched = 4, kExitNoParticipant = 5;

struct Options {
  std::string role, topic, room, key_room;
  bool all_rooms = false;
  int wait_ms = 3000;
};

template <class T>
void fill(T& s, const std::string& key_room) {
  ipc::copy_bounded(s.room_id, key_room);
}

respgate_v1_Command command_sample(const std::string& key_room) {
  respgate_v1_Command c{};
  fill(c, key_room);
  ipc::copy_bounded(c.issuer, "sec-probe");
  c.command_id = static_cast<std::uint64_t>(Clock::now().time_since_epoch().count());
  ipc::copy_bounded(c.kind, "disarm");
  return c;
}

template <class T>
int run_writer(const ipc::Participant& p, const dds_qos_t* q, const Options& o, T (*make)(const std::string&)) {
  ipc::Writer<T> writer(p, q);
  std::printf("created\n");
  std::fflush(stdout);
  bool matched = false;
  const auto end = Clock::now() + std::chrono::milliseconds(o.wait_ms);
  while (Clock::now() < end) {
    if (!matched && writer.matched_subscriptions() > 0) {
      matched = true;
      std::printf("matched\n");
      std::fflush(stdout);
    }
    writer.write(make(o.key_room));
    std::this_thread::sleep_for(kFramePeriod);
  }
  return matched ? kExitMatched : kExitUnmatched;
}

template <class T>
int run_reader(const ipc::Participant& p, const dds_qos_t* q, const Options& o) {
  ipc::Reader<T> reader(p, q);
  std::printf("created\n");
  std::fflush(stdout);
  std::size_t received = 0;
  std::uint32_t matched_max = 0;
  std::set<std::string> rooms;
  const auto end = Clock::now() + std::chrono::milliseconds(o.wait_ms);
  while (Clock::now() < end) {
    received += reader.take_each(std::chrono::milliseconds(50), [&](const T& s, const dds_sample_info_t&) {
      rooms.insert(std::string(ipc::bounded_view(s.room_id)));
    });
    matched_max = std::max(matched_max, reader.matched_publications());
  }
  std::string list;
  for (const auto& r : rooms) list += (list.empty() ? "" : ",") + r;
  std::printf("received %zu rooms=%s matched_max=%u\n", received, list.c_str(), matched_max);
  return received > 0 ? kExitMatched : kExitUnmatched;
}

respgate_v1_Disarm disarm_sample(const std::string& key_room) {
  respgate_v1_Disarm d{};
  fill(d, key_room);
  ipc::copy_bounded(d.issuer, "sec-probe");
  d.command_id = static_cast<std::uint64_t>(Clock::now().time_since_epoch().count());
  return d;
}

respgate_v1_GatingDecision decision_sample(const std::string& key_room) {
  respgate_v1_GatingDecision d{};
  fill(d, key_room);
  d.beam_enable = true;  // what an attacker would write
  return d;
}

respgate_v1_DaemonStatus status_sample(const std::string& key_room) {
  respgate_v1_DaemonStatus s{};
  fill(s, key_room);
  ipc::copy_bounded(s.state, "running");
  return s;
}

int run(const Options& o, const ipc::Participant& p) {
  const bool writer = o.role == "writer";
  if (o.topic == "command") {
    if (writer) return run_writer<respgate_v1_Command>(p, ipc::qos::command_writer().get(), o, command_sample);
    return run_reader<respgate_v1_Command>(p, ipc::qos::command_reader().get(), o);
  }
  if (o.topic == "disarm") {
    if (writer) return run_writer<respgate_v1_Disarm>(p, ipc::qos::disarm_writer().get(), o, disarm_sample);
    return run_reader<respgate_v1_Disarm>(p, ipc::qos::disarm_reader().get(), o);
  }
  if (o.topic == "decision") {
    if (writer)
      return run_writer<respgate_v1_GatingDecision>(p, ipc::qos::decision_writer(kFramePeriod).get(), o,
                                                    decision_sample);
    return run_reader<respgate_v1_GatingDecision>(p, ipc::qos::decision_monitor_reader().get(), o);
  }
  if (writer) return run_writer<respgate_v1_DaemonStatus>(p, ipc::qos::status_writer().get(), o, status_sample);
  return run_reader<respgate_v1_DaemonStatus>(p, ipc::qos::status_reader().get(), o);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"respgate-sec-probe: one DDS action, for the security tests"};
  Options o;
  app.add_option("role", o.role)->required()->check(CLI::IsMember({"writer", "reader"}));
  app.add_option("topic", o.topic)->required()->check(CLI::IsMember({"command", "disarm", "decision", "status"}));
  app.add_option("--room", o.room);
  app.add_flag("--all-rooms", o.all_rooms);
  app.add_option("--key-room", o.key_room);
  app.add_option("--wait-ms", o.wait_ms)->check(CLI::Range(0, 60000));
  CLI11_PARSE(app, argc, argv);
  if (o.all_rooms == !o.room.empty()) {
    std::fprintf(stderr, "give exactly one of --room and --all-rooms\n");
    return kExitError;
  }
  if (o.key_room.empty()) o.key_room = o.room;
  std::optional<ipc::Participant> participant;
  try {
    participant.emplace(o.all_rooms ? ipc::Partition::all_rooms() : ipc::Partition::room(o.room));
  } catch (const std::exception& e) {
    std::printf("no participant: %s\n", e.what());
    return kExitNoParticipant;
  }
  try {
    return run(o, *participant);
  } catch (const ipc::DdsError& e) {
    if (e.code() == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
      std::printf("refused: %s\n", e.what());
      return kExitRefused;
    }
    std::printf("error: %s\n", e.what());
    return kExitError;
  } catch (const std::exception& e) {
    std::printf("error: %s\n", e.what());
    return kExitError;
  }
}
