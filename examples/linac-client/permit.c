#include "permit.h"

#include <stddef.h>

void permit_init(struct permit* p, int64_t deadline_ns) {
  *p = (struct permit){.deadline_ns = deadline_ns, .future_tolerance_ns = 20 * 1000000LL};
}

bool permit_on_decision(struct permit* p, const struct decision_in* d, int64_t now_mono_ns) {
  if (p->have_decision && d->writer != p->writer) {
    // Another writer for the same room: only one daemon may speak for it. Adopt the new one
    // only once the old one is gone (no writer alive besides it).
    if (p->alive_writers > 1) return false;
    p->barrier_seq = d->decision_seq;
  } else if (!p->have_decision) {
    p->barrier_seq = d->decision_seq;  // a writer adopted: wait for its gate's qualification
  } else if (d->decision_seq <= p->newest_seq) {
    return false;  // duplicate or out of order
  }
  p->have_decision = true;
  p->writer = d->writer;
  p->newest_seq = d->decision_seq;
  p->received_mono_ns = now_mono_ns;
  p->decision_utc_ns = d->decision_utc_ns;
  p->frame_age_ns = d->capture_ns > 0 && d->decision_ns >= d->capture_ns ? d->decision_ns - d->capture_ns : 0;
  p->enables = d->beam_enable && d->hold_reasons == 0;
  if (p->enables && d->qualified_since_seq <= p->barrier_seq) p->enables = false;
  p->deadline_missed = false;
  return true;
}

void permit_on_alive_writers(struct permit* p, uint32_t alive) { p->alive_writers = alive; }

void permit_on_deadline_missed(struct permit* p) { p->deadline_missed = true; }

static const char* silence(struct permit* p, const char* why) {
  if (p->barrier_seq < p->newest_seq) p->barrier_seq = p->newest_seq;
  return why;
}

const char* permit_hold_reason(struct permit* p, int64_t now_mono_ns, int64_t now_utc_ns) {
  if (!p->have_decision) return "no decision yet";
  if (p->alive_writers == 0) return silence(p, "the daemon's writer is not alive (liveliness lost)");
  if (p->alive_writers > 1) return "more than one writer for the room";
  if (p->deadline_missed) return silence(p, "deadline missed (no decision within 2 frame periods)");
  if (now_mono_ns - p->received_mono_ns > p->deadline_ns) return silence(p, "no fresh decision within the deadline");
  // The age of the picture of the patient the decision rests on, by the two hosts' wall clocks.
  const int64_t age_ns = now_utc_ns - p->decision_utc_ns + p->frame_age_ns;
  if (age_ns > p->deadline_ns) return "the decision is older than the deadline (delayed, or the clocks differ)";
  if (age_ns < -p->future_tolerance_ns) return "the decision comes from the future (the clocks differ)";
  if (!p->enables) return "the decision holds the beam";
  return NULL;
}
