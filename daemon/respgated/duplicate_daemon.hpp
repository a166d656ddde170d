#pragma once
// One respgated per room. Two daemons deciding for one room would give the LINAC two sources
// of truth, so:
// - at start, before this daemon writes anything, it refuses to start (main.cpp, exit code
//   kExitRoomServed) when the room is served already: on this host, by the room's lock file
//   (RoomLock); over DDS, by another respgated's DaemonStatus for the room
//   (find_serving_daemon);
// - while it runs, another participant's GatingDecision for the room (two daemons that did
//   not see each other at start: a network partition that healed) holds the beam
//   (duplicate_daemon) in both daemons for as long as the other's decisions keep coming
//   (DuplicateWatch, polled by the publisher thread; processing only reads a flag).
#include <chrono>
#include <cstdint>
#include <string>

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "respgate.h"

namespace respgate {

// The exit code of a daemon that refuses to start because its room is served already:
// EX_UNAVAILABLE (sysexits.h). The systemd unit does not restart on it (RestartPreventExitStatus).
inline constexpr int kExitRoomServed = 69;

// The directory of the room lock files: $RUNTIME_DIRECTORY (systemd's RuntimeDirectory=, the
// first when it lists several), else "" (no lock file: the DDS check alone).
std::string room_lock_directory();

// An exclusive flock(2) on DIR/respgated-ROOM.lock, held for the life of the process. The
// kernel drops it when the process ends, however it ends: a crash leaves no stale lock.
class RoomLock {
 public:
  RoomLock(const std::string& directory, const std::string& room_id);
  ~RoomLock();
  RoomLock(const RoomLock&) = delete;
  RoomLock& operator=(const RoomLock&) = delete;

  [[nodiscard]] bool held() const { return fd_ >= 0; }
  [[nodiscard]] bool busy() const { return busy_; }  // another process holds it
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const std::string& error() const { return error_; }  // why it is not held
  [[nodiscard]] long holder_pid() const { return holder_pid_; }      // from the file, 0: unknown

 private:
  std::string path_, error_;
  int fd_ = -1;
  bool busy_ = false;
  long holder_pid_ = 0;
};

struct ServingDaemon {
  bool found = false;
  std::string version, source, state;
  std::string participant;  // the other daemon's DDS participant GUID, hex
};

// Waits up to wait for a DaemonStatus of room_id from another participant whose writer is
// alive and which is not stopping. DaemonStatus is transient-local, keep-last 1 per room: a
// live daemon's newest status reaches a new reader as soon as discovery has matched them, so
// wait must cover discovery (and the DDS Security handshake where it runs). Returns early on a
// find.
ServingDaemon find_serving_daemon(const ipc::Participant& participant, const std::string& room_id,
                                  std::chrono::milliseconds wait);

// Another daemon's decisions for this room, while running. A reader of GatingDecision that
// ignores this participant's own writers; poll() takes what arrived without waiting.
class DuplicateWatch {
 public:
  // release_after: how long after the other's newest decision the hold ends.
  DuplicateWatch(const ipc::Participant& participant, std::string room_id, std::int64_t release_after_ns);
  // True while another participant's decision for the room arrived within release_after.
  bool poll(std::int64_t now_ns);
  [[nodiscard]] const std::string& other_participant() const { return other_; }
  [[nodiscard]] std::uint64_t foreign_decisions() const { return foreign_; }

 private:
  std::string room_id_;
  std::int64_t release_after_ns_;
  ipc::QosPtr qos_;
  ipc::Reader<respgate_v1_GatingDecision> reader_;
  std::int64_t last_seen_ns_ = 0;
  std::uint64_t foreign_ = 0;
  std::string other_;
};

}  // namespace respgate
