#pragma once
// One loop of the daemon and the thread that runs it. The loop's body takes a stop token and
// returns once a stop is requested; stop() requests it and joins, and so does the destructor,
// so that a loop never outlives what it works on, even when an exception unwinds the daemon.
// An exception that escapes the body (a DDS entity that cannot be created, say) is logged,
// marks the daemon failed (SharedState::loop_failed, main stops it) and ends only this loop:
// never std::terminate beside the LINAC.
#include <atomic>
#include <functional>
#include <stop_token>
#include <string>
#include <thread>

namespace respgate {

class LoopThread {
 public:
  using Body = std::function<void(std::stop_token)>;

  LoopThread(std::string name, Body body, std::atomic<bool>& failed)
      : name_(std::move(name)), body_(std::move(body)), failed_(failed) {}
  ~LoopThread() { stop(); }
  LoopThread(const LoopThread&) = delete;
  LoopThread& operator=(const LoopThread&) = delete;

  void start();
  // Requests the stop and waits for the loop to return (nothing if it never started).
  void stop();
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  void run(std::stop_token stop) noexcept;

  std::string name_;
  Body body_;
  std::atomic<bool>& failed_;
  std::jthread thread_;
};

}  // namespace respgate
