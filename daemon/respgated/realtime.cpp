#include "daemon/respgated/realtime.hpp"

#include <cerrno>
#include <cstring>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

namespace respgate {

bool lock_memory(std::string& error) {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return true;
  error = std::strerror(errno);
  return false;
}

bool make_this_thread_realtime(int priority) {
  sched_param param{};
  param.sched_priority = priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) != 0) return false;
  return sched_getscheduler(0) == SCHED_FIFO;
}

void name_this_thread(const char* name) { pthread_setname_np(pthread_self(), name); }

}  // namespace respgate
