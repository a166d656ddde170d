#include "ipc/partition.hpp"

#include <stdexcept>

namespace respgate::ipc {

namespace {
constexpr std::size_t kMaxRoomIdChars = 63;  // the IDL's string<63> room_id
}  // namespace

bool valid_room_id(std::string_view room_id) noexcept {
  if (room_id.empty() || room_id.size() > kMaxRoomIdChars) return false;
  for (const char c : room_id) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

Partition Partition::room(std::string_view room_id) {
  if (!valid_room_id(room_id)) {
    throw std::invalid_argument("room id '" + std::string(room_id) +
                                "' is not valid: 1..63 letters, digits, '_', '-' or '.'");
  }
  return Partition(std::string(room_id), std::string(kPartitionPrefix) + std::string(room_id));
}

Partition Partition::all_rooms() { return Partition("", std::string(kPartitionPrefix) + "*"); }

}  // namespace respgate::ipc
