#pragma once
// An operator console in a test: writes Commands to one room as one issuer and waits up to 5 s
// for each one's CommandAck (nullopt: none came).
#include <optional>
#include <string>

#include "command_message.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

namespace respgate::test {

struct CommandOperator {
  std::string room, issuer;
  std::uint64_t id = 0;
  ipc::Participant participant;
  ipc::Writer<respgate_v1_Command> commands{participant, ipc::qos::command_writer().get()};
  ipc::Reader<respgate_v1_CommandAck> acks{participant, ipc::qos::command_ack_reader().get()};

  CommandOperator(const std::string& room_id, const std::string& issuer_name, int domain)
      : room(room_id),
        issuer(issuer_name),
        participant(ipc::Partition::room(room_id), static_cast<dds_domainid_t>(domain)) {}

  std::optional<respgate_v1_CommandAck> send(const char* kind, double lower = 0, double upper = 0,
                                             const char* region = "", const char* quantity = "") {
    const respgate_v1_Command c = command_message(room, issuer, ++id, kind, lower, upper, region, quantity);
    commands.write(c);
    std::optional<respgate_v1_CommandAck> ack;
    const std::int64_t end = now_ns() + 5'000'000'000;
    while (!ack && now_ns() < end)
      acks.take_each(std::chrono::milliseconds(10), [&](const respgate_v1_CommandAck& a, const dds_sample_info_t&) {
        if (a.command_id == c.command_id && ipc::bounded_view(a.issuer) == issuer) ack = a;
      });
    return ack;
  }
};

}  // namespace respgate::test
