#pragma once
// Why the beam is held. A decision enables the beam only when its mask is zero (fail-safe:
// every reason is a reason to hold, and an unknown bit is a reason too). The bit values are
// part of the wire contract (idl/respgate.idl) and of recorded sessions: never renumber.
#include <cstdint>
#include <string>

namespace respgate {

using HoldMask = std::uint32_t;

enum HoldReason : HoldMask {
  kHoldNotArmed = 1u << 0,          // the operator has not armed the gate
  kHoldNoFreshFrame = 1u << 1,      // no frame within the frame timeout
  kHoldNoCouch = 1u << 2,           // couch not found, or its pixels no longer lie on its plane
  kHoldNoPatient = 1u << 3,         // nothing (or too little) above the couch
  kHoldOutOfWindow = 1u << 4,       // gating signal outside the window
  kHoldLearning = 1u << 5,          // fewer regular cycles seen than the gate needs to track
  kHoldLowQuality = 1u << 6,        // no usable surrogate: NaN, too few points, or no fresh frame
  kHoldCameraFault = 1u << 7,       // the frame source reported a fault or a malformed frame
  kHoldFrameGap = 1u << 8,          // frames were lost before this one
  kHoldWatchdog = 1u << 9,          // a thread of the daemon missed its heartbeat
  kHoldShuttingDown = 1u << 10,     // the daemon is stopping
  kHoldCouchMoved = 1u << 11,       // the periodic re-check found the couch moved or tilted
  kHoldIrregular = 1u << 12,        // periodicity filter: irregular breathing (cough, motion, odd cycle)
  kHoldBaselineDrift = 1u << 13,    // the end-exhale baseline drifted: the patient has moved
  kHoldOverrun = 1u << 14,          // processing fell behind the frame rate
  kHoldRecordingFailed = 1u << 15,  // audit mode: decisions cannot be recorded (disk full, write error)
  kHoldDuplicateDaemon = 1u << 16,  // another respgated writes decisions for this room
  kHoldRequalifying = 1u << 17,     // a stall longer than the frame timeout: held until the gate has
                                    // seen a complete regular breathing cycle on fresh frames
                                    // (breath hold: until a hold has settled on fresh frames)
  // Breath-hold gating (core/gating/breath_hold.hpp):
  kHoldNoBaseline = 1u << 18,        // the free-breathing end-exhale baseline is not learned yet
  kHoldSettling = 1u << 19,          // in the band, not yet stable there for the settling time
  kHoldHoldTimeExceeded = 1u << 20,  // the hold lasted longer than the maximum: breathe out first
  kHoldTakingReference = 1u << 21,   // a reference hold is awaited to set the target band
};

inline constexpr HoldMask kAllKnownHoldReasons = (1u << 22) - 1;

// "not_armed|out_of_window"; "none" for an empty mask; unknown bits as "bit<n>".
std::string describe_hold_reasons(HoldMask mask);

}  // namespace respgate
