#pragma once
// Creates the topic of TopicTraits<T> on a participant. Cyclone returns a new topic entity for
// every call, all sharing the one topic of that name, so each reader/writer owns its own
// topic entity and can be destroyed independently. Default topic QoS: the reader and writer
// QoS of qos.hpp carry every policy that matters.
#include "ipc/dds_error.hpp"
#include "ipc/entity.hpp"
#include "ipc/participant.hpp"
#include "ipc/topics.hpp"

namespace respgate::ipc {

template <class T>
Entity create_topic(const Participant& participant) {
  return Entity(
      check(dds_create_topic(participant.get(), TopicTraits<T>::descriptor(), TopicTraits<T>::name(), nullptr, nullptr),
            "dds_create_topic"));
}

}  // namespace respgate::ipc
