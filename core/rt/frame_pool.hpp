#pragma once
// A fixed set of frames allocated at start, handed between the acquisition thread and the
// processing thread by index through two SPSC rings:
//   free ring:   processing -> acquisition (slots ready to be filled)
//   filled ring: acquisition -> processing (slots holding a new frame)
// Neither side allocates or locks in steady state. A slot is owned by exactly one side.
#include <array>
#include <bit>
#include <cstdint>

#include "core/camera/frame.hpp"
#include "core/rt/spsc_ring.hpp"

namespace respgate {

template <std::size_t Slots>
class FramePool {
 public:
  using Index = std::uint32_t;

  FramePool(int width, int height) {
    for (Index i = 0; i < Slots; ++i) {
      frames_[i].resize(width, height);
      free_.try_push(i);
    }
  }

  Frame& frame(Index i) { return frames_[i]; }

  // Acquisition side.
  bool acquire_free(Index& out) { return free_.try_pop(out); }
  bool publish_filled(Index i) { return filled_.try_push(i); }
  // Processing side.
  bool take_filled(Index& out) { return filled_.try_pop(out); }
  bool release(Index i) { return free_.try_push(i); }

  [[nodiscard]] std::size_t filled_approx() const { return filled_.size_approx(); }

 private:
  std::array<Frame, Slots> frames_;
  // Rings one larger than needed in power-of-two terms so that all slots fit in either.
  SpscRing<Index, (Slots <= 2 ? 2 : std::bit_ceil(Slots))> free_;
  SpscRing<Index, (Slots <= 2 ? 2 : std::bit_ceil(Slots))> filled_;
};

}  // namespace respgate
