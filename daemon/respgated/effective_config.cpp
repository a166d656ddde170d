#include "daemon/respgated/effective_config.hpp"

#include <openssl/evp.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

namespace respgate {

namespace {

// The order of a custom region's keys in the canonical text.
constexpr std::array<const char*, 6> kCustomRegionKeys = {"name",      "unit",       "along_min",
                                                          "along_max", "across_min", "across_max"};

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", c);
      out += escaped;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

// The shortest text that reads back to the same double, always with a '.' or an exponent
// (so that TOML reads a float).
std::string real_text(double v) {
  std::array<char, 64> buf{};
  // Plain decimals where they are short (20000000.0, not 2e+07), the exponent form elsewhere.
  const double magnitude = std::fabs(v);
  const bool plain = magnitude == 0.0 || (magnitude >= 1e-6 && magnitude < 1e15);
  const auto [end, ec] = plain ? std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed)
                               : std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), ec == std::errc() ? end : buf.data());
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

double number_of(const toml::node& n) {
  return n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
}

// A value in canonical form, of the default's type (a real key written as 3 is 3.0), so that
// one configuration always gives one text however its file spelt it.
std::string value_text(const toml::node& value, const toml::node& default_value) {
  if (default_value.is_floating_point()) return real_text(number_of(value));
  if (value.is_integer()) return std::to_string(value.as_integer()->get());
  if (value.is_boolean()) return value.as_boolean()->get() ? "true" : "false";
  if (value.is_string()) return quoted(value.as_string()->get());
  if (value.is_floating_point()) return real_text(value.as_floating_point()->get());
  throw std::runtime_error("unexpected TOML value type");
}

// [[regions.custom]] tables, every key (unit defaults to "fraction", as when it is read).
// Appended in steps, not "literal" + temporary: GCC 12 at -O3 warns falsely (-Wrestrict) there.
std::string custom_regions_text(const toml::array& regions) {
  std::string out;
  for (const toml::node& item : regions) {
    const toml::table& region = *item.as_table();
    out += "\n[[regions.custom]]\n";
    for (const char* key : kCustomRegionKeys) {
      const toml::node* v = region.get(key);
      if (std::string(key) == "name") {
        out += "name = ";
        out += quoted(v ? v->as_string()->get() : std::string()) + "\n";
      } else if (std::string(key) == "unit") {
        out += "unit = ";
        out += quoted(v ? v->as_string()->get() : std::string("fraction")) + "\n";
      } else if (v) {
        out += std::string(key) + " = " + real_text(number_of(*v)) + "\n";
      }
    }
  }
  return out;
}

// The command line's overrides, as the daemon applied them (command_line.cpp).
void set_command_line_keys(toml::table& merged, const DaemonConfig& c) {
  const auto set = [&](const char* section, const char* key, auto value) {
    merged[section].as_table()->insert_or_assign(key, value);
  };
  set("source", "kind", std::string(source_kind_name(c.source_kind)));
  set("source", "replay_file", c.replay_file);
  set("source", "replay_pacing", std::string(c.replay_realtime_pacing ? "realtime" : "fast"));
  set("source", "replay_loops", static_cast<std::int64_t>(c.replay_loops));
  set("daemon", "replay_couch_check", c.replay_couch_check);
  set("recording", "directory", c.recording.directory);
  set("gate", "arm_at_start", c.arm_at_start);
}

// Every key in the key table's order, from merged (the file over the defaults); the defaults
// give each key's type.
std::string canonical_text(const toml::table& merged, const toml::table& defaults) {
  std::string out = "# respgated effective configuration: every key\n";
  std::string section;
  for (const std::string& dotted : config_keys()) {
    const auto dot = dotted.find('.');
    const std::string sec = dotted.substr(0, dot), key = dotted.substr(dot + 1);
    if (sec != section) {
      out += "\n[" + sec + "]\n";
      section = sec;
    }
    const toml::node* value = merged.at_path(dotted).node();
    const toml::node* default_value = defaults.at_path(dotted).node();
    if (!value || !default_value) throw std::runtime_error("key " + dotted + " has no value");
    out += key + " = " + value_text(*value, *default_value) + "\n";
  }
  if (const toml::array* custom = merged.at_path("regions.custom").as_array()) out += custom_regions_text(*custom);
  return out;
}

// The file's keys over the defaults' (the file is valid: every key it has is a known one).
toml::table merge(const toml::table& defaults, const toml::table& file) {
  toml::table merged = defaults;
  for (auto&& [section, node] : file) {
    const toml::table* sub = node.as_table();
    if (!sub) continue;
    toml::table* target = merged[section].as_table();
    if (!target) {
      merged.insert_or_assign(section, toml::table{});
      target = merged[section].as_table();
    }
    for (auto&& [key, value] : *sub) target->insert_or_assign(key, value);
  }
  return merged;
}

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int size = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest.data(), &size, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed (OpenSSL EVP_Digest)");
  std::string hex;
  for (unsigned int i = 0; i < size; ++i) {
    char two[3];
    std::snprintf(two, sizeof two, "%02x", digest[i]);
    hex += two;
  }
  return hex;
}

std::optional<EffectiveConfig> effective_config(const std::string& file_text, const std::string& origin,
                                                const DaemonConfig& applied, std::string& error) {
  try {
    const std::string default_text = default_config_toml();
    const toml::table defaults = toml::parse(default_text, std::string_view("<defaults>"));
    const toml::table file = toml::parse(file_text, std::string_view(origin));
    toml::table merged = merge(defaults, file);
    set_command_line_keys(merged, applied);
    EffectiveConfig out;
    out.toml = canonical_text(merged, defaults);
    ConfigResult back = parse_config(out.toml, "<effective configuration>");
    if (!back.ok()) {
      error = "the effective configuration does not read back: ";
      error += back.describe_errors("<effective configuration>");
      return std::nullopt;
    }
    // The distance calibration is loaded again from the same file: compared by its file name.
    if (back.config.calibration_file == applied.calibration_file)
      back.config.pipeline.calibration = applied.pipeline.calibration;
    // The phantom's breath-hold waveform is made from the sim.* keys again: compared by them.
    if (back.config.sim_breathing == applied.sim_breathing &&
        (back.config.sim.waveform != nullptr) == (applied.sim.waveform != nullptr))
      back.config.sim.waveform = applied.sim.waveform;
    if (!(back.config == applied)) {
      error = "the effective configuration reads back to another configuration (did " + origin +
              " change while it was read?)";
      return std::nullopt;
    }
    out.sha256 = sha256_hex(out.toml);
    return out;
  } catch (const toml::parse_error& e) {
    error = origin + ": " + std::string(e.description());
  } catch (const std::exception& e) {
    error = origin + ": " + e.what();
  }
  return std::nullopt;
}

std::optional<EffectiveConfig> effective_config_of_file(const std::string& path, const DaemonConfig& applied,
                                                        std::string& error) {
  if (path.empty()) return effective_config("", "<built-in>", applied, error);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = path + ": cannot read the file";
    return std::nullopt;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return effective_config(text.str(), path, applied, error);
}

}  // namespace respgate
