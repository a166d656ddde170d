#pragma once
// One operator Command as the tests write it: every field from its arguments, the strings
// bounded as the IDL's types require.
#include <cstdint>
#include <string>

#include "ipc/topics.hpp"

namespace respgate::test {

inline respgate_v1_Command command_message(const std::string& room, const std::string& issuer, std::uint64_t id,
                                           const char* kind, double lower = 0.0, double upper = 0.0,
                                           const char* region = "", const char* quantity = "") {
  respgate_v1_Command c{};
  ipc::copy_bounded(c.room_id, room);
  ipc::copy_bounded(c.issuer, issuer);
  c.command_id = id;
  ipc::copy_bounded(c.kind, kind);
  c.lower = lower;
  c.upper = upper;
  ipc::copy_bounded(c.region, region);
  ipc::copy_bounded(c.quantity, quantity);
  return c;
}

}  // namespace respgate::test
