#include "daemon/respgated/loop_thread.hpp"

#include <exception>

#include <spdlog/spdlog.h>

namespace respgate {

void LoopThread::start() {
  thread_ = std::jthread([this](std::stop_token stop) { run(std::move(stop)); });
}

void LoopThread::stop() {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  thread_.join();
}

void LoopThread::run(std::stop_token stop) noexcept {
  try {
    body_(std::move(stop));
  } catch (const std::exception& e) {
    spdlog::critical("the {} thread failed: {}; stopping the daemon", name_, e.what());
    failed_.store(true, std::memory_order_release);
  } catch (...) {
    spdlog::critical("the {} thread failed; stopping the daemon", name_);
    failed_.store(true, std::memory_order_release);
  }
}

}  // namespace respgate
