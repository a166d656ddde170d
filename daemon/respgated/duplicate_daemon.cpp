#include "daemon/respgated/duplicate_daemon.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "drivers/clock.hpp"
#include "ipc/topics.hpp"

namespace respgate {

namespace {

std::string guid_text(const dds_guid_t& guid) {
  char text[2 * sizeof guid.v + 1];
  for (std::size_t i = 0; i < sizeof guid.v; ++i) std::snprintf(text + 2 * i, 3, "%02x", guid.v[i]);
  return text;
}

// The participant behind a matched writer, or "" when it is gone already.
std::string writer_participant(dds_entity_t reader, dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* writer = dds_get_matched_publication_data(reader, publication);
  if (!writer) return {};
  std::string text = guid_text(writer->participant_key);
  dds_builtintopic_free_endpoint(writer);
  return text;
}

ipc::QosPtr without_local(ipc::QosPtr qos) {
  dds_qset_ignorelocal(qos.get(), DDS_IGNORELOCAL_PARTICIPANT);
  return qos;
}

}  // namespace

std::string room_lock_directory() {
  const char* dir = std::getenv("RUNTIME_DIRECTORY");
  if (dir == nullptr || *dir == '\0') return {};
  std::string text = dir;
  return text.substr(0, text.find(':'));
}

RoomLock::RoomLock(const std::string& directory, const std::string& room_id)
    : path_(directory + "/respgated-" + room_id + ".lock") {
  fd_ = open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0640);
  if (fd_ < 0) {
    error_ = std::strerror(errno);
    return;
  }
  if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    busy_ = err == EWOULDBLOCK;
    error_ = busy_ ? "held by another process" : std::strerror(err);
    char text[32] = {};
    if (pread(fd_, text, sizeof text - 1, 0) > 0) holder_pid_ = std::strtol(text, nullptr, 10);
    close(fd_);
    fd_ = -1;
    return;
  }
  // For the message of the next one: who holds it.
  char text[32];
  const int n = std::snprintf(text, sizeof text, "%ld\n", static_cast<long>(getpid()));
  if (ftruncate(fd_, 0) != 0 || pwrite(fd_, text, static_cast<std::size_t>(n), 0) != n) {
    // The pid is only for messages; the lock itself holds.
  }
}

RoomLock::~RoomLock() {
  if (fd_ >= 0) close(fd_);  // the lock goes with the descriptor; the file stays (no race on unlink)
}

ServingDaemon find_serving_daemon(const ipc::Participant& participant, const std::string& room_id,
                                  std::chrono::milliseconds wait) {
  const ipc::QosPtr qos = without_local(ipc::qos::status_reader());
  ipc::Reader<respgate_v1_DaemonStatus> reader(participant, qos.get());
  ServingDaemon found;
  const std::int64_t end_ns = monotonic_ns() + std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count();
  for (std::int64_t now = monotonic_ns(); now < end_ns && !found.found; now = monotonic_ns()) {
    reader.take_each(std::chrono::nanoseconds(std::min<std::int64_t>(end_ns - now, 50'000'000)),
                     [&](const respgate_v1_DaemonStatus& s, const dds_sample_info_t& info) {
                       if (found.found || ipc::bounded_view(s.room_id) != room_id) return;
                       if (info.instance_state != DDS_IST_ALIVE || ipc::bounded_view(s.state) == "stopping") return;
                       found.found = true;
                       found.version = ipc::bounded_view(s.version);
                       found.source = ipc::bounded_view(s.source);
                       found.state = ipc::bounded_view(s.state);
                       found.participant = writer_participant(reader.get(), info.publication_handle);
                     });
  }
  return found;
}

DuplicateWatch::DuplicateWatch(const ipc::Participant& participant, std::string room_id, std::int64_t release_after_ns)
    : room_id_(std::move(room_id)),
      release_after_ns_(release_after_ns),
      qos_(without_local(ipc::qos::decision_monitor_reader())),
      reader_(participant, qos_.get()) {}

bool DuplicateWatch::poll(std::int64_t now_ns) {
  reader_.take_each(std::chrono::nanoseconds(0),
                    [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t& info) {
                      if (ipc::bounded_view(d.room_id) != room_id_) return;
                      const bool new_episode = last_seen_ns_ == 0 || now_ns - last_seen_ns_ > release_after_ns_;
                      ++foreign_;
                      last_seen_ns_ = now_ns;
                      // Who it is, for the log: looked up once per episode (the lookup allocates).
                      if (new_episode || other_.empty())
                        other_ = writer_participant(reader_.get(), info.publication_handle);
                    });
  return last_seen_ns_ != 0 && now_ns - last_seen_ns_ <= release_after_ns_;
}

}  // namespace respgate
