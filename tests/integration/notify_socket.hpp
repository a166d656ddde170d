#pragma once
// systemd's notification socket, played by a test: a datagram socket to point NOTIFY_SOCKET
// at; drain() collects what the daemon sent (READY=1, WATCHDOG=1, STOPPING=1, ...).
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "daemon_process.hpp"

namespace respgate::test {

struct Notification {
  std::string text;
  std::int64_t at_ns;
};

class NotifySocket {
 public:
  explicit NotifySocket(std::string path) : path_(std::move(path)) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path_.c_str());
    unlink(path_.c_str());
    ok_ = fd_ >= 0 && bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;

  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  void drain(std::vector<Notification>& out) {
    char buf[512];
    for (;;) {
      const ssize_t n = recv(fd_, buf, sizeof buf - 1, 0);
      if (n <= 0) return;
      out.push_back({std::string(buf, static_cast<std::size_t>(n)), now_ns()});
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool ok_ = false;
};

// The times of the WATCHDOG=1 pings among the notifications.
inline std::vector<std::int64_t> watchdog_pings(const std::vector<Notification>& notes) {
  std::vector<std::int64_t> pings;
  for (const auto& n : notes)
    if (n.text.find("WATCHDOG=1") != std::string::npos) pings.push_back(n.at_ns);
  return pings;
}

inline int pings_between(const std::vector<std::int64_t>& pings, std::int64_t from_ns, std::int64_t to_ns) {
  int n = 0;
  for (const std::int64_t p : pings) n += (p >= from_ns && p < to_ns) ? 1 : 0;
  return n;
}

}  // namespace respgate::test
