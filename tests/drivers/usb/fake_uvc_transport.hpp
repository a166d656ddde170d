#pragma once
// A UvcTransport without a device, for tests of the layers above it. The test scripts a stream
// (payloads with their host receive times, transport gaps, a disconnect, each after a delay of
// real time) that the fake plays on a std::jthread of its own to the listener, between start()
// and stop(), as a libusb event thread would. A disconnect takes the device away: the fake
// stops playing until it is opened and started again, and open() fails (kNoDevice) until the
// test attaches it again; what the script holds after the disconnect plays after that start.
// open() can be told to fail with any status. Every call is counted.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <mutex>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "drivers/clock.hpp"
#include "drivers/usb/uvc_transport.hpp"

namespace respgate::uvc::test {

class FakeUvcTransport final : public UvcTransport {
 public:
  explicit FakeUvcTransport(UvcNegotiatedStream negotiated) : negotiated_(std::move(negotiated)) {}
  ~FakeUvcTransport() override { stop(); }
  FakeUvcTransport(const FakeUvcTransport&) = delete;
  FakeUvcTransport& operator=(const FakeUvcTransport&) = delete;

  // ---- the script (any thread) ----
  // host_receive_ns 0: the fake's CLOCK_MONOTONIC when it hands the payload over.
  void payload(std::vector<std::uint8_t> bytes, std::int64_t host_receive_ns = 0,
               std::chrono::nanoseconds delay = std::chrono::nanoseconds(0)) {
    push({Kind::kPayload, std::move(bytes), host_receive_ns, delay});
  }
  void gap(std::chrono::nanoseconds delay = std::chrono::nanoseconds(0)) { push({Kind::kGap, {}, 0, delay}); }
  void disconnect(std::chrono::nanoseconds delay = std::chrono::nanoseconds(0)) {
    push({Kind::kDisconnect, {}, 0, delay});
  }
  // True once everything scripted so far was handed to the listener (false after the timeout,
  // e.g. while events wait behind a disconnect).
  bool wait_until_played(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return script_.empty() && !in_flight_; });
  }

  // ---- the device ----
  void attach() {
    std::lock_guard lock(mutex_);
    present_ = true;
  }
  void detach() {
    std::lock_guard lock(mutex_);
    present_ = false;
  }
  // open() fails with this status (kOk: it succeeds again), while the device is present.
  void fail_open(UvcTransportStatus status, std::string message = "") {
    std::lock_guard lock(mutex_);
    open_failure_ = {status, std::move(message)};
  }
  // What the next open() reports as negotiated.
  void set_negotiated(UvcNegotiatedStream negotiated) {
    std::lock_guard lock(mutex_);
    negotiated_ = std::move(negotiated);
  }

  // ---- what happened ----
  [[nodiscard]] int open_calls() const { return open_calls_.load(); }
  [[nodiscard]] int start_calls() const { return start_calls_.load(); }
  [[nodiscard]] int stop_calls() const { return stop_calls_.load(); }
  [[nodiscard]] int close_calls() const { return close_calls_.load(); }
  [[nodiscard]] bool is_open() const { return open_.load(); }
  // CLOCK_MONOTONIC just before the last on_disconnect() was called (0: none yet).
  [[nodiscard]] std::int64_t disconnect_delivered_ns() const { return disconnect_delivered_ns_.load(); }
  [[nodiscard]] std::uint64_t events_played() const { return events_played_.load(); }

  // ---- UvcTransport ----
  UvcTransportResult open(const UvcStreamRequest& request, UvcNegotiatedStream& negotiated) override {
    ++open_calls_;
    std::lock_guard lock(mutex_);
    if (!present_) return {UvcTransportStatus::kNoDevice, "fake: no device " + id(request) + " attached"};
    if (!open_failure_.ok()) return open_failure_;
    negotiated = negotiated_;
    open_ = true;
    return {};
  }
  UvcTransportResult start(UvcStreamListener& listener) override {
    ++start_calls_;
    if (!open_) return {UvcTransportStatus::kIoError, "fake: start() before open()"};
    if (player_.joinable()) return {UvcTransportStatus::kIoError, "fake: started twice"};
    player_ = std::jthread([this, &listener](std::stop_token stop) { play(stop, listener); });
    return {};
  }
  void stop() noexcept override {
    ++stop_calls_;
    if (player_.joinable()) {
      player_.request_stop();
      player_.join();
    }
    player_ = std::jthread();
  }
  void close() noexcept override {
    ++close_calls_;
    open_ = false;
  }

 private:
  enum class Kind : std::uint8_t { kPayload, kGap, kDisconnect };
  struct Event {
    Kind kind = Kind::kPayload;
    std::vector<std::uint8_t> bytes;
    std::int64_t host_receive_ns = 0;
    std::chrono::nanoseconds delay{0};
  };

  static std::string id(const UvcStreamRequest& request) {
    char text[16];
    std::snprintf(text, sizeof text, "%04x:%04x", request.vendor_id, request.product_id);
    return text;
  }

  void push(Event event) {
    {
      std::lock_guard lock(mutex_);
      script_.push_back(std::move(event));
    }
    changed_.notify_all();
  }

  void play(std::stop_token stop, UvcStreamListener& listener) {
    for (;;) {
      Event event;
      {
        std::unique_lock lock(mutex_);
        if (!changed_.wait(lock, stop, [&] { return !script_.empty(); })) return;
        // The event stays at the front while its delay runs, so a stop() then loses nothing.
        const auto delay = script_.front().delay;
        if (delay.count() > 0) {
          changed_.wait_for(lock, stop, delay, [] { return false; });
          if (stop.stop_requested()) return;
        }
        event = std::move(script_.front());
        script_.pop_front();
        in_flight_ = true;
        if (event.kind == Kind::kDisconnect) present_ = false;  // before the listener can reopen
      }
      switch (event.kind) {
        case Kind::kPayload:
          listener.on_payload(event.bytes, event.host_receive_ns != 0 ? event.host_receive_ns : monotonic_ns());
          break;
        case Kind::kGap: listener.on_transport_gap(); break;
        case Kind::kDisconnect:
          disconnect_delivered_ns_.store(monotonic_ns());
          listener.on_disconnect();
          break;
      }
      ++events_played_;
      {
        std::lock_guard lock(mutex_);
        in_flight_ = false;
      }
      changed_.notify_all();
      if (event.kind == Kind::kDisconnect) {
        // Nothing more arrives from a device that went away, until it is started again.
        std::unique_lock lock(mutex_);
        changed_.wait(lock, stop, [] { return false; });
        return;
      }
    }
  }

  std::mutex mutex_;
  std::condition_variable_any changed_;
  std::deque<Event> script_;
  bool in_flight_ = false;
  bool present_ = true;
  UvcTransportResult open_failure_;
  UvcNegotiatedStream negotiated_;

  std::atomic<int> open_calls_{0}, start_calls_{0}, stop_calls_{0}, close_calls_{0};
  std::atomic<bool> open_{false};
  std::atomic<std::int64_t> disconnect_delivered_ns_{0};
  std::atomic<std::uint64_t> events_played_{0};
  std::jthread player_;  // last: joined before the rest goes
};

}  // namespace respgate::uvc::test
