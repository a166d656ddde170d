#pragma once
// The one exception type of ipc/: a failed Cyclone DDS call, with the call's name and the
// return code's text, e.g. "dds_create_writer: Inconsistent policy (rc -8)".
#include <dds/dds.h>

#include <stdexcept>
#include <string>

namespace respgate::ipc {

class DdsError : public std::runtime_error {
 public:
  DdsError(const char* call, dds_return_t rc);
  dds_return_t code() const noexcept { return rc_; }

 private:
  dds_return_t rc_;
};

// Returns rc (an entity handle or a count) when it is not negative, throws DdsError otherwise.
inline dds_return_t check(dds_return_t rc, const char* call) {
  if (rc < 0) throw DdsError(call, rc);
  return rc;
}

}  // namespace respgate::ipc
