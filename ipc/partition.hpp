#pragma once
// The DDS partition a participant's readers and writers live in.
//
// Each room's topics live in the partition "respgate.ROOM" (e.g. respgate.room1), so that a
// DDS Security grant can name one room (scripts/site-pki.sh). A participant of one room sees
// only that room. "All rooms" is the wildcard partition "respgate.*" (a monitor): Cyclone
// matches a wildcard on one side against the other side's name (fnmatch), never two
// wildcards against each other, so an all-rooms reader matches every room's writers and no
// wildcard writer exists (Writer<T> refuses to be created in it).
//
// Room ids: 1..63 letters, digits, '_', '-' or '.', as daemon.room_id allows (no partition
// wildcard can slip in).
#include <string>
#include <string_view>

namespace respgate::ipc {

inline constexpr std::string_view kPartitionPrefix = "respgate.";

// Whether room_id is a valid room id (see above).
bool valid_room_id(std::string_view room_id) noexcept;

class Partition {
 public:
  // Throws std::invalid_argument, naming the id, when room_id is not a valid room id.
  static Partition room(std::string_view room_id);
  static Partition all_rooms();

  bool is_all_rooms() const noexcept { return room_.empty(); }
  const std::string& room_id() const noexcept { return room_; }  // "" for all rooms
  const std::string& name() const noexcept { return name_; }     // the DDS partition name

 private:
  Partition(std::string room, std::string name) : room_(std::move(room)), name_(std::move(name)) {}
  std::string room_;
  std::string name_;
};

}  // namespace respgate::ipc
