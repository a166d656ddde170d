#pragma once
// Where the beam permit goes: the LINAC's interlock input. Real hardware (a relay on a GPIO or
// a fieldbus output) implements this interface; until then the permit is written to a log.
// set() is called on every transition and periodically with the current state, so a hardware
// output can run its own watchdog (no call within its timeout = permit off).
#include <cstdint>
#include <cstdio>

namespace respgate {

class InterlockOutput {
 public:
  virtual ~InterlockOutput() = default;
  // why: a NUL-terminated text, owned by the caller (the loop formats it into a buffer of its own).
  virtual void set(bool permit, std::int64_t now_ns, const char* why) = 0;
};

// Logs transitions, one line each, to a stream (stdout by default).
class LogInterlockOutput final : public InterlockOutput {
 public:
  explicit LogInterlockOutput(std::FILE* out = stdout) : out_(out) {}
  void set(bool permit, std::int64_t now_ns, const char* why) override;

 private:
  std::FILE* out_;
  bool known_ = false;
  bool last_ = false;
};

}  // namespace respgate
