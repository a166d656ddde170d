#include "interlock_output.hpp"

#include <ctime>

namespace respgate {

void LogInterlockOutput::set(bool permit, std::int64_t now_ns, const char* why) {
  if (known_ && permit == last_) return;
  known_ = true;
  last_ = permit;
  timespec wall{};
  clock_gettime(CLOCK_REALTIME, &wall);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", gmtime(&wall.tv_sec));
  std::fprintf(out_, "%s.%03ldZ mono_ns=%lld permit=%s %s\n", stamp, wall.tv_nsec / 1'000'000,
               static_cast<long long>(now_ns), permit ? "ON" : "OFF", why);
  std::fflush(out_);
}

}  // namespace respgate
