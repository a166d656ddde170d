#pragma once
// Real-time scheduling for the acquisition and processing threads. Refusal (no privilege,
// RT group scheduling in a cgroup) is not fatal: the caller logs it once and runs without.
#include <string>

namespace respgate {

// Locks current and future pages (mlockall). False with error set to the reason when refused.
[[nodiscard]] bool lock_memory(std::string& error);
// SCHED_FIFO at priority for the calling thread; verified with sched_getscheduler(0), not
// glibc's cached attributes. Returns true when the thread really runs SCHED_FIFO.
bool make_this_thread_realtime(int priority);
// Names the calling thread (visible in top -H, /proc/<pid>/task/*/comm).
void name_this_thread(const char* name);

}  // namespace respgate
