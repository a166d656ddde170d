#pragma once
// The effective configuration as canonical TOML text: every key of the key table, the file's
// value where it sets one and the default elsewhere, plus the keys the command line may
// override (source.*, recording.directory, gate.arm_at_start, daemon.replay_couch_check) as
// the daemon applied them. respgated --print-config -c FILE prints it, the session header holds
// it with its digest, and respgatectl replay reads it back: parse_config() of the text gives
// the configuration it was made from (a test holds the round trip), and the text of that
// configuration is the same text again.
#include <optional>
#include <string>

#include "daemon/respgated/config.hpp"

namespace respgate {

struct EffectiveConfig {
  std::string toml;    // canonical: the same configuration always gives the same bytes
  std::string sha256;  // lower-case hex SHA-256 of toml
};

// From the configuration file's text (empty: the built-in configuration) and the configuration
// the daemon runs with (that file with the command line's overrides). nullopt with error set
// when the text does not parse, or does not read back to applied (the file changed between
// two reads, say).
std::optional<EffectiveConfig> effective_config(const std::string& file_text, const std::string& origin,
                                                const DaemonConfig& applied, std::string& error);

// Reads the file (path empty: the built-in configuration) and makes its effective configuration.
std::optional<EffectiveConfig> effective_config_of_file(const std::string& path, const DaemonConfig& applied,
                                                        std::string& error);

// Lower-case hex SHA-256 (OpenSSL's libcrypto).
std::string sha256_hex(const std::string& bytes);

}  // namespace respgate
