#pragma once
// A typed DDS data writer for one of the IDL topic types (see topics.hpp).
//
// write() serialises the sample before it returns and never takes ownership: a sample may
// point its bounded sequences at caller-owned arrays (_buffer = array, _release = false).
// A reliable write can block up to the QoS's max_blocking_time (1 ms, qos.cpp): call it from
// the publisher thread, never from the real-time path.
//
// The writer lives in the participant's room partition (its publisher). A participant of all
// rooms (a wildcard partition) cannot have a writer: it would write into every room.
#include "ipc/dds_error.hpp"
#include "ipc/entity.hpp"
#include "ipc/participant.hpp"
#include "ipc/topic.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>

namespace respgate::ipc {

template <class T>
class Writer {
 public:
  Writer(const Participant& p, const dds_qos_t* writer_qos)
      : topic_(create_topic<T>(p)),
        writer_(check(dds_create_writer(room_publisher(p), topic_.get(), writer_qos, nullptr), "dds_create_writer")) {}

  void write(const T& sample) { check(dds_write(writer_.get(), &sample), "dds_write"); }

  // For MANUAL_BY_TOPIC liveliness when there is nothing to write (every write asserts too).
  void assert_liveliness() { check(dds_assert_liveliness(writer_.get()), "dds_assert_liveliness"); }

  dds_entity_t get() const { return writer_.get(); }

  uint32_t matched_subscriptions() const {
    dds_publication_matched_status_t st{};
    check(dds_get_publication_matched_status(writer_.get(), &st), "dds_get_publication_matched_status");
    return st.current_count;
  }

 private:
  static dds_entity_t room_publisher(const Participant& p) {
    if (p.partition().is_all_rooms()) {
      throw std::logic_error(std::string("no writer of ") + TopicTraits<T>::name() +
                             " in all rooms: a writer belongs to one room");
    }
    return p.publisher();
  }

  // Declaration order matters: the writer is deleted before its topic.
  Entity topic_;
  Entity writer_;
};

}  // namespace respgate::ipc
