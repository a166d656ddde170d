#pragma once
// A typed DDS data reader for one of the IDL topic types (see topics.hpp), with its own
// waitset so that take_each can wait for data without a listener (listeners run on Cyclone's
// threads; this keeps all user code on the caller's thread). It lives in the participant's
// partition (its subscriber): one room, or every room for an all-rooms participant.
#include "ipc/dds_error.hpp"
#include "ipc/entity.hpp"
#include "ipc/participant.hpp"
#include "ipc/topic.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>

namespace respgate::ipc {

template <class T>
class Reader {
 public:
  // listener (optional, copied by Cyclone): attached at creation, so that no event that
  // happens before it is missed (0.10.2 can miss events pending when one is set later). Its
  // callbacks run on Cyclone's threads, one at a time per reader: they must never block.
  Reader(const Participant& p, const dds_qos_t* reader_qos, const dds_listener_t* listener = nullptr)
      : topic_(create_topic<T>(p)),
        reader_(check(dds_create_reader(p.subscriber(), topic_.get(), reader_qos, listener), "dds_create_reader")),
        // Any state: the condition stays triggered while anything (data or an instance state
        // change without data) is in the reader, and take_each takes it all.
        read_condition_(check(dds_create_readcondition(reader_.get(), DDS_ANY_STATE), "dds_create_readcondition")),
        waitset_(check(dds_create_waitset(p.get()), "dds_create_waitset")) {
    check(dds_waitset_attach(waitset_.get(), read_condition_.get(), 0), "dds_waitset_attach");
  }

  // Waits up to timeout for data (not at all when timeout <= 0), then takes every available
  // sample and calls fn(const T&, const dds_sample_info_t&) for each one with valid data.
  // The samples are loans of the reader: fn must copy what it keeps. Returns the number of
  // valid samples passed to fn. If fn throws, the loan is returned and the exception passes.
  // max_samples bounds one call (a caller that serves something else between calls).
  template <class F>
  std::size_t take_each(std::chrono::nanoseconds timeout, F&& fn, std::size_t max_samples = SIZE_MAX) {
    if (timeout.count() > 0) {
      check(dds_waitset_wait(waitset_.get(), nullptr, 0, static_cast<dds_duration_t>(timeout.count())),
            "dds_waitset_wait");
    }
    std::size_t valid = 0, taken = 0;
    while (taken < max_samples) {
      void* samples[kBatch] = {};  // null pointers: Cyclone lends its own buffers
      dds_sample_info_t infos[kBatch];
      const auto batch = static_cast<uint32_t>(std::min<std::size_t>(kBatch, max_samples - taken));
      const dds_return_t n = check(dds_take(reader_.get(), samples, infos, batch, batch), "dds_take");
      if (n == 0) break;
      const LoanGuard loan{reader_.get(), samples, n};
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;  // instance state change only (dispose, no writers)
        fn(*static_cast<const T*>(samples[i]), infos[i]);
        ++valid;
      }
      taken += static_cast<std::size_t>(n);
      if (n < static_cast<dds_return_t>(batch)) break;
    }
    return valid;
  }

  // Liveliness of the matched writers; reading it resets the *_change fields.
  dds_liveliness_changed_status_t liveliness_changed() {
    dds_liveliness_changed_status_t st{};
    check(dds_get_liveliness_changed_status(reader_.get(), &st), "dds_get_liveliness_changed_status");
    return st;
  }

  // Deadline misses (per instance); reading it resets total_count_change.
  dds_requested_deadline_missed_status_t deadline_missed() {
    dds_requested_deadline_missed_status_t st{};
    check(dds_get_requested_deadline_missed_status(reader_.get(), &st), "dds_get_requested_deadline_missed_status");
    return st;
  }

  uint32_t matched_publications() const {
    dds_subscription_matched_status_t st{};
    check(dds_get_subscription_matched_status(reader_.get(), &st), "dds_get_subscription_matched_status");
    return st.current_count;
  }

  dds_entity_t get() const { return reader_.get(); }
  dds_entity_t read_condition() const { return read_condition_.get(); }

  // take_each's wait also ends when `other` has data: one loop serving two topics.
  template <class U>
  void wake_also_on(const Reader<U>& other) {
    check(dds_waitset_attach(waitset_.get(), other.read_condition(), 1), "dds_waitset_attach");
  }

 private:
  static constexpr uint32_t kBatch = 32;

  struct LoanGuard {
    dds_entity_t reader;
    void** samples;
    int32_t count;
    ~LoanGuard() { static_cast<void>(dds_return_loan(reader, samples, count)); }
  };

  // Declaration order matters: deleted in reverse (waitset, condition, reader, topic).
  Entity topic_;
  Entity reader_;
  Entity read_condition_;
  Entity waitset_;
};

}  // namespace respgate::ipc
