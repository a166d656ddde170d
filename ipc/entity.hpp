#pragma once
// Owning handle of one Cyclone entity (participant, topic, reader, writer, waitset):
// dds_delete on destruction, move-only. Deleting an entity deletes its children too, so an
// entity whose parent was deleted first is simply gone (the late dds_delete is harmless).
#include <dds/dds.h>

#include <utility>

namespace respgate::ipc {

class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) noexcept : handle_(handle) {}
  ~Entity() { reset(); }

  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const noexcept { return handle_; }
  explicit operator bool() const noexcept { return handle_ > 0; }

  void reset() noexcept {
    // The return code is ignored on purpose: ALREADY_DELETED after a parent's deletion is
    // expected, and nothing useful can be done about another failure in a destructor.
    if (handle_ > 0) static_cast<void>(dds_delete(handle_));
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

}  // namespace respgate::ipc
