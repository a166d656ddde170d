// The conventions all four tools follow (docs/tools.md): --version, the same exit status table
// in every --help, one exit status per class of outcome (0 success, 1 refused, 2 no answer,
// 64 usage, 78 configuration), range errors that read like "--domain: 400 is out of range
// 0..230", respgatectl's --json, and the DDS domain: chosen by --domain over dds.domain_id over
// RESPGATE_DDS_DOMAIN, logged at start, and a daemon answered only on its own domain.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "daemon/common/dds_domain.hpp"
#include "daemon_process.hpp"

using namespace respgate;
using Catch::Matchers::Contains;

namespace {

std::string linac_path() { return test::binary_dir() + "/daemon/respgate-linac/respgate-linac"; }
std::string calibrate_path() { return test::binary_dir() + "/daemon/respgate-calibrate/respgate-calibrate"; }

struct Run {
  int exit_status = -1;
  std::string out, err;
};

// Runs a shell command line (environment assignments may lead it), stdout and stderr apart.
Run run(const std::string& command) {
  const std::string out = test::temp_path("conv.out"), err = test::temp_path("conv.err");
  const int status = std::system((command + " >" + out + " 2>" + err + " </dev/null").c_str());
  Run r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, test::read_file(out), test::read_file(err)};
  std::remove(out.c_str());
  std::remove(err.c_str());
  return r;
}

// Two domains of the integration tests' range (100..199), apart from each other.
int domain_a() { return 100 + static_cast<int>(getpid() % 100); }
int domain_b() { return 100 + static_cast<int>((getpid() + 50) % 100); }

std::string exit_status_block(const std::string& help) {
  const auto at = help.find("Exit status:");
  return at == std::string::npos ? std::string() : help.substr(at);
}

struct Tool {
  std::string name, path;
};

std::vector<Tool> tools() {
  return {{"respgated", test::respgated_path()},
          {"respgatectl", test::respgatectl_path()},
          {"respgate-linac", linac_path()},
          {"respgate-calibrate", calibrate_path()}};
}

}  // namespace

TEST_CASE("every tool prints its name and version, and the same exit status table in --help") {
  std::string first_block;
  for (const Tool& tool : tools()) {
    INFO(tool.name);
    const Run version = run(tool.path + " --version");
    CHECK(version.exit_status == 0);
    CHECK(version.out == tool.name + " " + RESPGATE_PROJECT_VERSION + "\n");

    const Run help = run(tool.path + " --help");
    CHECK(help.exit_status == 0);
    const std::string block = exit_status_block(help.out);
    CHECK_THAT(block, Contains("  64  usage: an error on the command line"));
    CHECK_THAT(block, Contains("  78  configuration: a bad configuration file"));
    if (first_block.empty()) first_block = block;
    CHECK(block == first_block);
  }
}

TEST_CASE("every command-line error exits 64, and a range error names the option, the value and the range") {
  for (const Tool& tool : tools()) {
    INFO(tool.name);
    // respgatectl's subcommand given: its absence is an error of its own (also 64).
    const Run unknown = run(tool.path + " --no-such-option" + (tool.name == "respgatectl" ? " status" : ""));
    CHECK(unknown.exit_status == 64);
    CHECK_THAT(unknown.err, Contains("--no-such-option"));
  }
  struct Case {
    std::string command, message;
  };
  const std::vector<Case> cases = {
      {test::respgatectl_path() + " --domain 400 status", "--domain: 400 is out of range 0..230"},
      {test::respgated_path() + " --domain 231", "--domain: 231 is out of range 0..230"},
      {linac_path() + " --domain 999", "--domain: 999 is out of range 0..230"},
      {test::respgated_path() + " --duration -1", "--duration: -1 is out of range: must be 0 or greater"},
      {test::respgatectl_path() + " status --timeout 0", "--timeout: 0 is out of range: must be greater than 0"},
      {test::respgatectl_path() + " monitor --interval-ms 10", "--interval-ms: 10 is out of range 50..60000"},
      {linac_path() + " --clock-tolerance-ms 200", "--clock-tolerance-ms: 200 is out of range 0..100"},
      {calibrate_path() + " --simulate --out x --block 0", "--block: 0 is out of range 1..256"},
      {calibrate_path() + " optical --session /dev/null --out y --max-view-rms-px 0.001",
       "--max-view-rms-px: 0.001 is out of range 0.01..100"},
      {test::respgatectl_path(), "A subcommand is required"},
      {test::respgatectl_path() + " set-window 1", "UPPER is required"},
      {calibrate_path() + " --simulate", "--out is required"},
      {test::respgated_path() + " --replay-fast --check-config", "--replay-fast: needs --replay FILE"},
  };
  for (const Case& c : cases) {
    INFO(c.command);
    const Run r = run(c.command);
    CHECK(r.exit_status == 64);
    CHECK_THAT(r.err, Contains(c.message));
    CHECK(r.err.find("1797693") == std::string::npos);  // no double's largest value as a bound
  }
}

TEST_CASE("a bad configuration exits 78") {
  const std::string bad = test::temp_path("conv-bad.toml");
  test::write_file(bad, "[dds]\ndomain_id = 400\n");
  const Run daemon = run(test::respgated_path() + " --check-config -c " + bad);
  CHECK(daemon.exit_status == 78);
  CHECK_THAT(daemon.err, Contains("dds.domain_id: value 400 is outside [-1, 230]"));
  // respgatectl replay reads the session's header first: a real (short) session file.
  const std::string session = test::temp_path("conv-session.rgrec");
  REQUIRE(run(test::binary_dir() + "/tests/tools/respgate-sim-session --out " + session +
              " --seconds 0.5 --width 64 --height 48")
              .exit_status == 0);
  const Run replay = run(test::respgatectl_path() + " replay " + session + " --config " + bad);
  std::remove(session.c_str());
  CHECK(replay.exit_status == 78);
  CHECK_THAT(replay.err, Contains("dds.domain_id"));
  std::remove(bad.c_str());

  // An option refused only with this configuration (a clinical source) is a usage error.
  const std::string uvc = test::temp_path("conv-uvc.toml");
  test::write_file(uvc, "[source]\nkind = \"uvc\"\n[usb]\ncamera_id = \"1234:5678\"\n");
  CHECK(run(test::respgated_path() + " --check-config -c " + uvc).exit_status == 0);
  const Run armed = run(test::respgated_path() + " --check-config --arm-at-start -c " + uvc);
  CHECK(armed.exit_status == 64);
  CHECK_THAT(armed.err, Contains("--arm-at-start: allowed only with the simulated or replayed source"));
  std::remove(uvc.c_str());

  for (const std::string& command : {test::respgatectl_path() + " status --timeout 0.2",
                                     linac_path() + " --duration 0.2", test::respgated_path() + " --check-config"}) {
    INFO(command);
    const Run r = run("RESPGATE_DDS_DOMAIN=lots " + command);
    CHECK(r.exit_status == 78);
    CHECK_THAT(r.err, Contains("RESPGATE_DDS_DOMAIN"));
  }
}

TEST_CASE("a failure at run time, or input that cannot be used, exits 1") {
  const Run calibrate = run(calibrate_path() + " --session " + test::temp_path("none.rgrec") +
                            " --board-distance-mm 1000 --out " + test::temp_path("none.rgcal"));
  CHECK(calibrate.exit_status == 1);
  const Run linac = run(linac_path() + " --domain " + std::to_string(domain_b()) +
                        " --duration 1 --decision-log /nonexistent-dir/decisions.log");
  CHECK(linac.exit_status == 1);
  CHECK_THAT(linac.err, Contains("/nonexistent-dir/decisions.log"));
  const Run replay = run(test::respgatectl_path() + " replay /dev/null");
  CHECK(replay.exit_status == 1);
  const Run daemon = run(test::respgated_path() + " --domain " + std::to_string(domain_b()) +
                         " --replay /dev/null --skip-duplicate-check");
  CHECK(daemon.exit_status == 1);
  CHECK_THAT(daemon.err, Contains("not a recording"));
}

TEST_CASE("the DDS domain: --domain over dds.domain_id over RESPGATE_DDS_DOMAIN over Cyclone's default") {
  const char* saved = std::getenv("RESPGATE_DDS_DOMAIN");
  const std::string restore = saved ? saved : "";
  setenv("RESPGATE_DDS_DOMAIN", "12", 1);
  CHECK(cli::choose_domain(5, 7).domain == 5);
  CHECK(cli::choose_domain(5, 7).origin == "--domain");
  CHECK(cli::choose_domain(cli::kDomainNotGiven, 7).domain == 7);
  CHECK(cli::choose_domain(cli::kDomainNotGiven, 7).origin == "dds.domain_id");
  CHECK(cli::choose_domain(cli::kDomainNotGiven, cli::kDomainNotGiven).domain == 12);
  CHECK(cli::choose_domain(cli::kDomainNotGiven, cli::kDomainNotGiven).origin == "RESPGATE_DDS_DOMAIN");
  unsetenv("RESPGATE_DDS_DOMAIN");
  CHECK(cli::choose_domain(cli::kDomainNotGiven, cli::kDomainNotGiven).domain == DDS_DOMAIN_DEFAULT);
  CHECK(cli::choose_domain(cli::kDomainNotGiven, cli::kDomainNotGiven).origin == "Cyclone's default");
  setenv("RESPGATE_DDS_DOMAIN", "abc", 1);
  CHECK_THROWS_AS(cli::choose_domain(cli::kDomainNotGiven, cli::kDomainNotGiven), std::invalid_argument);
  CHECK(cli::choose_domain(cli::kDomainNotGiven, 3).domain == 3);  // not consulted
  if (saved)
    setenv("RESPGATE_DDS_DOMAIN", restore.c_str(), 1);
  else
    unsetenv("RESPGATE_DDS_DOMAIN");
}

TEST_CASE("a camera that cannot be reached exits 2") {
  const std::string config_path = test::temp_path("conv-camera.toml");
  test::write_file(config_path,
                   "[daemon]\nroom_id = \"conv-camera\"\nrealtime = false\nduplicate_check_ms = 200\n"
                   "[source]\nkind = \"uvc\"\n[usb]\ncamera_id = \"1234:5678\"\n");
  const Run r = run(test::respgated_path() + " -c " + config_path + " --domain " + std::to_string(domain_b()));
  CHECK(r.exit_status == 2);
  CHECK_THAT(r.err, Contains("camera not reachable: "));
  CHECK_THAT(r.err, Contains("1234:5678"));
  std::remove(config_path.c_str());
}

TEST_CASE("no daemon answering exits 2") {
  const std::string ctl = test::respgatectl_path() + " --room conv-nobody --domain " + std::to_string(domain_b());
  for (const std::string& command :
       {ctl + " status --timeout 0.5", ctl + " arm --timeout 0.5", ctl + " monitor --duration 0.5 --interval-ms 100"}) {
    INFO(command);
    const Run r = run(command);
    CHECK(r.exit_status == 2);
    CHECK_THAT(r.err, Contains("DDS domain " + std::to_string(domain_b()) + " (from --domain)"));
  }
}

TEST_CASE("a daemon on --domain N is answered there and not elsewhere; status and monitor --json; refusal exits 1") {
  const int domain = domain_a(), other = domain_b();
  const std::string config_path = test::temp_path("conv.toml");
  // The configuration and the environment name other domains: the command line wins.
  test::write_file(config_path, "[daemon]\nroom_id = \"conv\"\nrealtime = false\n[dds]\ndomain_id = " +
                                    std::to_string(other) + "\n");
  const std::string log_path = test::temp_path("conv-daemon.log");
  test::ChildProcess daemon(
      {test::respgated_path(), "-c", config_path, "--domain", std::to_string(domain), "--skip-duplicate-check"},
      {"RESPGATE_DDS_DOMAIN=" + std::to_string(other)}, log_path);
  REQUIRE(daemon.started());
  const std::string ctl = test::respgatectl_path() + " --room conv --domain " + std::to_string(domain);

  Run status;
  for (int attempt = 0; attempt < 20 && status.exit_status != 0; ++attempt) status = run(ctl + " status --json");
  INFO(daemon.log());
  REQUIRE(status.exit_status == 0);
  CHECK_THAT(daemon.log(), Contains("room conv: joined DDS domain " + std::to_string(domain) + " (from --domain)"));
  const nlohmann::json s = nlohmann::json::parse(status.out);
  CHECK(s.at("room_id") == "conv");
  CHECK(s.at("version") == RESPGATE_PROJECT_VERSION);
  CHECK(s.at("armed") == false);
  CHECK(s.at("hold_reasons").is_array());
  CHECK(s.at("frames_received").is_number_unsigned());
  CHECK(s.at("status_utc").get<std::string>().back() == 'Z');

  {  // not seen from another domain
    const Run elsewhere =
        run(test::respgatectl_path() + " --room conv --domain " + std::to_string(other) + " status --timeout 1");
    CHECK(elsewhere.exit_status == 2);
    // RESPGATE_DDS_DOMAIN names the daemon's domain: found without --domain.
    const Run by_env = run("RESPGATE_DDS_DOMAIN=" + std::to_string(domain) + " " + test::respgatectl_path() +
                           " --room conv status --json");
    CHECK(by_env.exit_status == 0);
    CHECK_THAT(by_env.err, Contains("(from RESPGATE_DDS_DOMAIN)"));
  }
  {  // monitor --json: one object per line per interval
    const Run monitor = run(ctl + " monitor --json --duration 1.5 --interval-ms 250");
    CHECK(monitor.exit_status == 0);
    std::istringstream lines(monitor.out);
    int objects = 0, with_decision = 0;
    for (std::string line; std::getline(lines, line);) {
      const nlohmann::json j = nlohmann::json::parse(line);  // throws (fails) on anything but JSON
      ++objects;
      CHECK(j.at("room_id") == "conv");
      if (j.at("decision").is_null()) continue;
      ++with_decision;
      CHECK(j.at("decision").at("beam_on") == false);
      CHECK(j.at("decision").at("hold_reasons").is_array());
      CHECK(j.at("decision").at("window_lower").is_number());
    }
    CHECK(objects >= 4);
    CHECK(with_decision >= 2);
  }
  {  // a refused command exits 1, an accepted one 0
    const Run refused = run(ctl + " set-window 5 1");
    CHECK(refused.exit_status == 1);
    CHECK_THAT(refused.out, Contains("refused: "));
    CHECK(run(ctl + " disarm").exit_status == 0);
  }
  {  // respgate-linac logs the domain it joined
    const Run linac = run(linac_path() + " --room conv --domain " + std::to_string(domain) + " --duration 0.3");
    CHECK(linac.exit_status == 0);
    CHECK_THAT(linac.out, Contains("respgate-linac: joined DDS domain " + std::to_string(domain) + " (from --domain)"));
  }
  daemon.signal(SIGTERM);
  CHECK(daemon.wait_exit(std::chrono::seconds(10)) == 0);
  std::remove(config_path.c_str());
}

TEST_CASE("respgatectl devices --json: one object, its exit status that of the listing") {
  const Run r = run(test::respgatectl_path() + " devices --json");
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const std::string outcome = j.at("outcome");
  CHECK(j.at("video_devices").is_array());
  if (outcome == "listed") CHECK(r.exit_status == 0);
  if (outcome == "no_usb_bus") CHECK(r.exit_status == 2);
  if (outcome == "libusb_failed") CHECK(r.exit_status == 1);
  CHECK((outcome == "listed" || outcome == "no_usb_bus" || outcome == "libusb_failed"));
}
