// ReplaySource's refusals: an argument its callers must have checked (a negative loop count)
// is a precondition, std::invalid_argument; a file that cannot be replayed is an edge error,
// std::runtime_error naming the path.
#include <catch2/catch.hpp>

#include <stdexcept>
#include <string>

#include "drivers/replay/replay_source.hpp"

using namespace respgate;

TEST_CASE("replay: a negative loop count is a precondition, refused before the file is opened") {
  ReplayOptions options;
  options.path = "/nonexistent/session.rgrec";  // never opened: the argument is checked first
  options.loops = -1;
  try {
    ReplaySource source(options);
    FAIL("a negative loop count was accepted");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()) == "replay: loops must be 0 (for ever) or more, got -1");
  }
}

TEST_CASE("replay: a file that cannot be opened is a runtime error naming the path") {
  ReplayOptions options;
  options.path = "/nonexistent/session.rgrec";
  try {
    ReplaySource source(options);
    FAIL("a missing file was accepted");
  } catch (const std::invalid_argument&) {
    FAIL("a missing file is not an invalid argument");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("/nonexistent/session.rgrec") != std::string::npos);
  }
}
