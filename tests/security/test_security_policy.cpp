// The production refusal: respgated and respgate-linac with --require-security (the systemd
// units) refuse to run unsecured (exit 77) unless the configuration says explicitly that this
// is a development setup; without the flag (demo, tests) they run and say UNSECURED.
// These runs are unsecured, so no PKI is needed; the secured starts are in test_security_dds.
#include "security_site.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <string>

using namespace respgate::test;
using namespace std::chrono_literals;

namespace {

constexpr int kExitUnsecured = 77;

std::string linac_path() { return binary_dir() + "/daemon/respgate-linac/respgate-linac"; }

struct Outcome {
  int exit_code;
  std::string log;
};

Outcome run_unsecured(const std::vector<std::string>& argv, const std::string& name) {
  ChildProcess p(argv, isolated_env(take_loopback_uri(), ""), temp_path(name + ".log"));
  REQUIRE(p.started());
  Outcome o{p.wait_exit(60s), p.log()};
  INFO(o.log);
  return o;
}

}  // namespace

TEST_CASE("respgated --require-security refuses to run unsecured", "[security]") {
  const Outcome o = run_unsecured({respgated_path(), "--require-security", "--duration", "5"}, "refuse-daemon");
  INFO(o.log);
  CHECK(o.exit_code == kExitUnsecured);
  CHECK(o.log.find("refusing to start: --require-security needs DDS Security") != std::string::npos);
  CHECK(o.log.find("security.development_setup = true") != std::string::npos);
  CHECK(o.log.find("ready:") == std::string::npos);  // nothing was published
}

TEST_CASE("respgated --require-security runs unsecured only with security.development_setup", "[security]") {
  const std::string config = temp_path("dev.toml");
  write_file(config, "[security]\ndevelopment_setup = true\n");
  const Outcome o =
      run_unsecured({respgated_path(), "--require-security", "--config", config, "--duration", "2"}, "dev-daemon");
  INFO(o.log);
  CHECK(o.exit_code == 0);
  CHECK(o.log.find("DEVELOPMENT SETUP") != std::string::npos);
  CHECK(o.log.find("UNSECURED") != std::string::npos);
}

TEST_CASE("respgated without --require-security runs unsecured and says so", "[security]") {
  const Outcome o = run_unsecured({respgated_path(), "--duration", "1"}, "plain-daemon");
  INFO(o.log);
  CHECK(o.exit_code == 0);
  CHECK(o.log.find("DDS: UNSECURED (no DDS Security in the Cyclone configuration), partition respgate.room1") !=
        std::string::npos);
}

TEST_CASE("respgate-linac --require-security refuses unsecured unless --development-setup", "[security]") {
  const Outcome refused = run_unsecured({linac_path(), "--require-security", "--duration", "5"}, "refuse-linac");
  INFO(refused.log);
  CHECK(refused.exit_code == kExitUnsecured);
  CHECK(refused.log.find("refusing to start") != std::string::npos);
  CHECK(refused.log.find("--development-setup") != std::string::npos);

  const Outcome dev =
      run_unsecured({linac_path(), "--require-security", "--development-setup", "--duration", "1"}, "dev-linac");
  INFO(dev.log);
  CHECK(dev.exit_code == 0);
  CHECK(dev.log.find("DEVELOPMENT SETUP") != std::string::npos);

  const Outcome plain = run_unsecured({linac_path(), "--duration", "1"}, "plain-linac");
  CHECK(plain.exit_code == 0);
  CHECK(plain.log.find("UNSECURED") != std::string::npos);
}
