// The effective configuration (daemon/respgated/effective_config.hpp): every key, the file
// over the defaults, as TOML that reads back to the same configuration; one text (and digest)
// per configuration however the file spelt it; respgated --print-config -c FILE prints it and
// logs its digest at start; the session header holds it and respgatectl replay uses it.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "core/recording/recording_writer.hpp"
#include "daemon/respgated/config.hpp"
#include "daemon/respgated/effective_config.hpp"
#include "daemon_process.hpp"
#include "session_files.hpp"

using namespace respgate;

namespace {

// Many keys off their defaults, of every type, and custom regions.
const char* const kFile =
    "[daemon]\nrealtime = false\nroom_id = \"room7\"\n"
    "[gate]\nwindow_lower = -1\nwindow_upper = 2.0\nregion = \"chest\"\nmode = \"amplitude\"\n"
    "hysteresis = 0.1\nrequired_regular_cycles = 4\n"
    "[filters]\nbinning = \"2\"\nbilateral_enabled = true\n"
    "[recording]\nmax_file_minutes = 0.5\nmax_total_gb = 1.5\n"
    "[regions]\nlayout = \"custom\"\n"
    "[[regions.custom]]\nname = \"chest\"\nalong_min = 0\nalong_max = 0.5\nacross_min = 0.0\nacross_max = 1\n"
    "[[regions.custom]]\nname = \"belly\"\nunit = \"mm\"\nalong_min = 200.0\nalong_max = 400.0\n"
    "across_min = -100.0\nacross_max = 100.0\n";

EffectiveConfig effective_of(const std::string& text) {
  const ConfigResult parsed = parse_config(text, "test.toml");
  INFO(parsed.describe_errors("test.toml"));
  REQUIRE(parsed.ok());
  std::string error;
  const std::optional<EffectiveConfig> effective = effective_config(text, "test.toml", parsed.config, error);
  INFO(error);
  REQUIRE(effective);
  return *effective;
}

// A copy of session with its header's configuration and digest replaced (the records as they were).
std::string with_header_config(const std::string& session, const std::string& name, const std::string& toml,
                               const std::string& sha256) {
  const std::vector<std::uint8_t> bytes = test::read_bytes(session);
  const test::SessionContents s = test::read_session(session);
  REQUIRE(s.opened);
  recording::SessionHeader header = s.header;
  header.config_toml = toml;
  header.config_sha256 = sha256;
  recording::Bytes out;
  std::string error;
  REQUIRE(recording::append_file_header(out, header, error));
  // The old header: magic (8), length (4), the JSON, its CRC (4).
  const std::uint32_t old_len =
      bytes[8] | bytes[9] << 8 | bytes[10] << 16 | static_cast<std::uint32_t>(bytes[11]) << 24;
  out.insert(out.end(), bytes.begin() + 16 + old_len, bytes.end());
  const std::string path = test::temp_path(name);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size()));
  return path;
}

}  // namespace

TEST_CASE("effective config: every key, reading back to the same configuration, canonical") {
  const ConfigResult file = parse_config(kFile, "test.toml");
  REQUIRE(file.ok());
  const EffectiveConfig effective = effective_of(kFile);
  // Every key is in it, each once.
  for (const std::string& key : config_keys()) {
    INFO(key);
    const std::string name = key.substr(key.find('.') + 1) + " = ";
    CHECK(effective.toml.find("\n" + name) != std::string::npos);
  }
  // It reads back to the configuration it was made from, custom regions and all.
  const ConfigResult back = parse_config(effective.toml, "<effective>");
  INFO(back.describe_errors("<effective>"));
  REQUIRE(back.ok());
  CHECK(back.config == file.config);
  CHECK(back.config.pipeline.segmentation.layout.custom.size() == 2);
  CHECK(back.config.recording.max_file_minutes == 0.5);
  // The text of that configuration is the same text: one configuration, one digest.
  CHECK(effective_of(effective.toml).toml == effective.toml);
  CHECK(effective_of(effective.toml).sha256 == effective.sha256);
  CHECK(effective.sha256.size() == 64);
  // However the file spells a value (an integer for a real key, keys in another order).
  const EffectiveConfig respelt =
      effective_of("[gate]\nwindow_upper = 2.5\nwindow_lower = -1.0\n[daemon]\nrealtime = false\n");
  const EffectiveConfig spelt =
      effective_of("[daemon]\nrealtime = false\n[gate]\nwindow_lower = -1\nwindow_upper = 2.5\n");
  CHECK(respelt.toml == spelt.toml);
  // A different configuration has a different text and digest.
  CHECK(effective_of("[gate]\nwindow_upper = 2.4\n").sha256 != effective_of("").sha256);
}

TEST_CASE("effective config: the defaults' text is every default, and SHA-256 is SHA-256") {
  const EffectiveConfig defaults = effective_of("");
  CHECK(parse_config(defaults.toml, "<effective>").config == parse_config("", "<defaults>").config);
  CHECK(defaults.toml.find("\nwindow_upper = 2.5\n") != std::string::npos);
  CHECK(defaults.toml.find("\nroom_id = \"room1\"\n") != std::string::npos);
  // The test vector of FIPS 180-2.
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST_CASE("effective config: the command line's overrides are in it as the daemon applied them") {
  ConfigResult parsed = parse_config("", "test.toml");
  REQUIRE(parsed.ok());
  parsed.config.source_kind = SourceKind::kReplay;
  parsed.config.replay_file = "/data/a session.rgrec";
  parsed.config.replay_realtime_pacing = false;
  parsed.config.recording.directory = "/data/rec";
  parsed.config.arm_at_start = true;
  std::string error;
  const auto effective = effective_config("", "<built-in>", parsed.config, error);
  INFO(error);
  REQUIRE(effective);
  CHECK(parse_config(effective->toml, "<effective>").config == parsed.config);
  CHECK(effective->toml.find("replay_file = \"/data/a session.rgrec\"") != std::string::npos);
}

TEST_CASE("config: recording.max_file_minutes and max_total_gb are range-checked, naming the key") {
  const auto first_error = [](const std::string& toml) {
    const ConfigResult r = parse_config(toml, "test.toml");
    return r.ok() ? std::string("accepted") : r.errors.front().key + ": " + r.errors.front().message;
  };
  CHECK(first_error("[recording]\nmax_file_minutes = 0") == "accepted");
  CHECK(first_error("[recording]\nmax_file_minutes = 0.02") == "accepted");
  CHECK(first_error("[recording]\nmax_file_minutes = 0.001")
            .find("recording.max_file_minutes: value 0.001 is "
                  "neither 0") == 0);
  CHECK(first_error("[recording]\nmax_file_minutes = -5").find("recording.max_file_minutes") == 0);
  CHECK(first_error("[recording]\nmax_file_minutes = \"1h\"") ==
        "recording.max_file_minutes: expected a number, got a string");
  CHECK(first_error("[recording]\nmax_total_gb = -1").find("recording.max_total_gb: value -1 is outside") == 0);
  CHECK(parse_config("", "x").config.recording.max_file_minutes == 60.0);
  CHECK(parse_config("", "x").config.recording.max_total_gb == 0.0);
}

TEST_CASE("respgated --print-config -c FILE prints the effective configuration, which respgated reads back") {
  const std::string file = test::temp_path("eff.toml"), printed = test::temp_path("eff-printed.toml");
  const std::string again = test::temp_path("eff-again.toml");
  test::write_file(file, kFile);
  REQUIRE(test::run(test::respgated_path() + " --print-config -c " + file + " >" + printed) == 0);
  const std::string text = test::read_file(printed);
  CHECK(text == effective_of(kFile).toml);
  // respgated accepts it, and prints the same text for it.
  REQUIRE(test::run(test::respgated_path() + " --check-config -c " + printed + " >/dev/null") == 0);
  REQUIRE(test::run(test::respgated_path() + " --print-config -c " + printed + " >" + again) == 0);
  CHECK(test::read_file(again) == text);
  // Without -c: the documented defaults, as before.
  REQUIRE(test::run(test::respgated_path() + " --print-config >" + again) == 0);
  CHECK(test::read_file(again).find("# respgated configuration: every key with its default") == 0);
}

TEST_CASE("the session header holds the effective configuration; respgatectl replay uses it unless --config") {
  const std::string session = test::temp_path("eff-source.rgrec");
  REQUIRE(test::make_sim_session(session, 12.0, 96, 96));
  const std::string config = test::temp_path("eff-run.toml");
  // A window unlike the default's, so that a replay with the defaults would differ.
  test::write_file(
      config,
      "[daemon]\nrealtime = false\n[recording]\nframes = true\n[gate]\nwindow_lower = -0.5\nwindow_upper = 1.5\n");
  const std::string dir = test::temp_path("eff-rec");
  std::filesystem::remove_all(dir);
  const std::string log = test::temp_path("eff-daemon.log");
  const int domain = 100 + static_cast<int>(getpid() % 100);
  REQUIRE(test::run("RESPGATE_DDS_DOMAIN=" + std::to_string(domain) + " " + test::respgated_path() + " -c " + config +
                    " --replay " + session + " --replay-fast --arm-at-start --skip-duplicate-check --record-dir " +
                    dir + " >" + log + " 2>&1") == 0);
  const std::string daemon_log = test::read_file(log);
  INFO(daemon_log);
  const auto files = test::files_in(dir, ".rgrec");
  REQUIRE(files.size() == 1);
  const test::SessionContents s = test::read_session(files[0]);
  REQUIRE(s.opened);
  // The header: the configuration the daemon ran with (--replay and --record-dir included), its
  // digest, logged at start, and the version.
  const ConfigResult ran = parse_config(s.header.config_toml, "<header>");
  REQUIRE(ran.ok());
  CHECK(ran.config.pipeline.gate.window_upper == 1.5);
  CHECK(ran.config.source_kind == SourceKind::kReplay);
  CHECK(ran.config.recording.directory == dir);
  CHECK(s.header.config_sha256 == sha256_hex(s.header.config_toml));
  CHECK(daemon_log.find("sha256 " + s.header.config_sha256) != std::string::npos);
  CHECK(s.header.software_version.rfind("respgated ", 0) == 0);

  const auto replay = [&](const std::string& name, const std::string& extra) {
    const std::string csv = test::temp_path(name + ".csv");
    REQUIRE(test::run(test::respgatectl_path() + " replay " + files[0] + " --csv " + csv + " " + extra + " 2>" + csv +
                      ".err") == 0);
    return std::make_pair(test::read_bytes(csv), test::read_file(csv + ".err"));
  };
  const auto own = replay("eff-own", "");
  const auto same = replay("eff-same", "--config " + config);
  const auto defaults = replay("eff-defaults", "--config /dev/null");
  CHECK(own.first == same.first);      // the header's configuration is the one it ran with
  CHECK(own.first != defaults.first);  // and not the defaults
  CHECK(own.second.find("--config") == std::string::npos);
  CHECK(same.second.find("not the one the session ran with (--config)") != std::string::npos);
  // An older file (no configuration in its header) replays with the defaults, and says so.
  const auto older = [&] {
    const std::string csv = test::temp_path("eff-older.csv");
    REQUIRE(test::run(test::respgatectl_path() + " replay " + session + " --csv " + csv + " 2>" + csv + ".err") == 0);
    return test::read_file(csv + ".err");
  }();
  CHECK(older.find("replaying with the defaults") != std::string::npos);
}

TEST_CASE("respgatectl replay refuses a header configuration it cannot use, or whose digest is wrong, saying why") {
  const std::string session = test::temp_path("eff-bad-source.rgrec");
  REQUIRE(test::make_sim_session(session, 2.0, 96, 96));
  const auto replay = [&](const std::string& file, const std::string& extra) {
    const std::string err = file + ".err";
    const int status = test::run(test::respgatectl_path() + " replay " + file + " " + extra + " 2>" + err);
    return std::make_pair(status, test::read_file(err));
  };
  const std::string good_toml = "[gate]\nwindow_upper = 2.0\n";
  SECTION("a key this version does not know") {
    const std::string toml = "[gate]\nno_such_key = 1\n";
    const auto [status, err] = replay(with_header_config(session, "eff-unknown.rgrec", toml, sha256_hex(toml)), "");
    INFO(err);
    CHECK(status == 78);
    CHECK(err.find("gate.no_such_key: unknown key") != std::string::npos);
    CHECK(err.find("give one with --config FILE") != std::string::npos);
  }
  SECTION("a digest that is not the configuration's") {
    const auto [status, err] =
        replay(with_header_config(session, "eff-digest.rgrec", good_toml, std::string(64, '0')), "");
    INFO(err);
    CHECK(status == 78);
    CHECK(err.find("config_sha256: the header's configuration does not match its digest") != std::string::npos);
  }
  SECTION("a good one is used, and --config overrides a bad one") {
    const std::string good = with_header_config(session, "eff-good.rgrec", good_toml, sha256_hex(good_toml));
    CHECK(replay(good, "").first == 0);
    const std::string bad = with_header_config(session, "eff-bad.rgrec", good_toml, std::string(64, '0'));
    CHECK(replay(bad, "--config /dev/null").first == 0);
  }
}
