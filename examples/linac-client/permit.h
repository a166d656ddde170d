#pragma once
// The beam permit a LINAC client derives from a room's GatingDecisions (docs/integration.md,
// "What a LINAC client must check"). Pure logic, no DDS: times are passed in.
#include <stdbool.h>
#include <stdint.h>

struct permit {
  int64_t deadline_ns;          // a decision older than this (by receipt or by its own clock) holds
  int64_t future_tolerance_ns;  // how far a decision may come from this host's future
  bool have_decision;
  uint64_t writer;  // the publication handle of the one daemon adopted for the room
  uint64_t newest_seq;
  int64_t received_mono_ns;  // when the newest decision came (this host's CLOCK_MONOTONIC)
  int64_t decision_utc_ns;   // when it was made (the daemon's wall clock)
  int64_t frame_age_ns;      // how old its frame was then (decision_ns - capture_ns)
  bool enables;              // it enables: beam_enable and hold_reasons == 0
  uint64_t barrier_seq;      // after a silence or a new writer: on only once qualified_since_seq > this
  uint32_t alive_writers;    // from liveliness_changed
  bool deadline_missed;      // since the newest decision
};

struct decision_in {
  uint64_t writer, decision_seq, qualified_since_seq;
  bool beam_enable;
  uint32_t hold_reasons;
  int64_t decision_utc_ns;
  int64_t decision_ns, capture_ns;  // the daemon's CLOCK_MONOTONIC: only their difference is used
};

void permit_init(struct permit* p, int64_t deadline_ns);
// A decision of the room. Returns false when it is refused (out of order, or a second writer).
bool permit_on_decision(struct permit* p, const struct decision_in* d, int64_t now_mono_ns);
void permit_on_alive_writers(struct permit* p, uint32_t alive);
void permit_on_deadline_missed(struct permit* p);
// NULL when the beam may be on now, otherwise why it holds. A hold that means silence (stale,
// lost writer, missed deadline) sets the barrier: the gate must re-qualify after it.
const char* permit_hold_reason(struct permit* p, int64_t now_mono_ns, int64_t now_utc_ns);
