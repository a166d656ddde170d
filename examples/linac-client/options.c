#include "options.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static bool parse_number(const char* name, const char* text, double min, double max, double* out) {
  char* end = NULL;
  const double v = strtod(text, &end);
  if (end == text || *end != '\0' || !isfinite(v) || v < min || v > max) {
    fprintf(stderr, "respgate-linac-client: %s must be a number in [%g, %g], got '%s'\n", name, min, max, text);
    return false;
  }
  *out = v;
  return true;
}

// Room ids as respgate allows them: 1..63 letters, digits, '_', '-' or '.'.
static bool valid_room(const char* room) {
  const size_t n = strlen(room);
  if (n == 0 || n > 63) return false;
  return strspn(room, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.") == n;
}

static void usage(void) {
  fprintf(stderr,
          "usage: respgate-linac-client [--room ROOM] [--frame-rate-hz HZ] [--deadline-ms MS] [--duration-s S]\n"
          "  prints the room's beam state from respgated's decisions, and HOLD when they stop\n");
}

bool parse_options(int argc, char** argv, struct options* o) {
  *o = (struct options){.room = "room1", .frame_rate_hz = 20.0, .deadline_ms = 150.0, .duration_s = 0.0, .domain = -1};
  static const struct option longopts[] = {{"room", required_argument, NULL, 'r'},
                                           {"frame-rate-hz", required_argument, NULL, 'f'},
                                           {"deadline-ms", required_argument, NULL, 'd'},
                                           {"duration-s", required_argument, NULL, 't'},
                                           {"help", no_argument, NULL, 'h'},
                                           {NULL, 0, NULL, 0}};
  int c;
  while ((c = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
    bool ok = true;
    switch (c) {
      case 'r': o->room = optarg; break;
      case 'f': ok = parse_number("--frame-rate-hz", optarg, 1.0, 1000.0, &o->frame_rate_hz); break;
      case 'd': ok = parse_number("--deadline-ms", optarg, 1.0, 300.0, &o->deadline_ms); break;
      case 't': ok = parse_number("--duration-s", optarg, 0.0, 86400.0, &o->duration_s); break;
      case 'h': usage(); exit(0);
      default: usage(); return false;
    }
    if (!ok) return false;
  }
  if (optind < argc) {
    fprintf(stderr, "respgate-linac-client: unexpected argument '%s'\n", argv[optind]);
    return false;
  }
  if (!valid_room(o->room)) {
    fprintf(stderr, "respgate-linac-client: --room '%s' is not a room id (1..63 letters, digits, '_', '-', '.')\n",
            o->room);
    return false;
  }
  const char* domain = getenv("RESPGATE_DDS_DOMAIN");
  if (domain != NULL && *domain != '\0') {
    double d = 0;
    if (!parse_number("RESPGATE_DDS_DOMAIN", domain, 0, 230, &d) || d != floor(d)) return false;
    o->domain = (int)d;
  }
  return true;
}
