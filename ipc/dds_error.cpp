#include "ipc/dds_error.hpp"

namespace respgate::ipc {

DdsError::DdsError(const char* call, dds_return_t rc)
    : std::runtime_error(std::string(call) + ": " + dds_strretcode(rc) + " (rc " + std::to_string(rc) + ")"), rc_(rc) {}

}  // namespace respgate::ipc
