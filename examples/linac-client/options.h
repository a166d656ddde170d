#pragma once
// The client's command line. Exit status 64 (EX_USAGE) for a bad one.
#include <stdbool.h>

struct options {
  const char* room;      // --room: the treatment room (room_id, partition respgate.ROOM)
  double frame_rate_hz;  // --frame-rate-hz: the daemon's frame rate, for the QoS
  double deadline_ms;    // --deadline-ms: a decision older than this holds
  double duration_s;     // --duration-s: stop after this long (0: at SIGINT/SIGTERM)
  int domain;            // RESPGATE_DDS_DOMAIN, or -1 for Cyclone's default domain
};

// Fills *o from argv and the environment; on an error prints it, naming the problem, and
// returns false.
bool parse_options(int argc, char** argv, struct options* o);
