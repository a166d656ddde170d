#pragma once
// A fixed set of frames allocated at start, handed from one producer thread to one consumer
// thread by index through two SPSC rings:
//   free ring:   consumer -> producer (slots ready to be filled)
//   filled ring: producer -> consumer (slots holding a new frame)
// respgated has three: acquisition -> processing (the camera's frames), processing -> couch
// re-check (snapshots) and processing -> recorder (frame copies). Neither side allocates or
// locks in steady state. A slot is owned by exactly one side at a time.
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
  // Each ring's capacity is Slots rounded up to a power of two (at least 2), so every slot fits
  // in either ring: publish_filled() and release() of a slot taken from the other ring never fail.
  SpscRing<Index, (Slots <= 2 ? 2 : std::bit_ceil(Slots))> free_;
  SpscRing<Index, (Slots <= 2 ? 2 : std::bit_ceil(Slots))> filled_;
};

}  // namespace respgate
