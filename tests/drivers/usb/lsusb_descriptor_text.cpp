// lsusb -v text back to descriptor bytes: see the header. Sizes by name, where the prefix does
// not say it:
//   bcd...            2 bytes, printed as "1.50" (binary-coded decimal 0x0150)
//   dwClockFrequency  4 bytes, printed in MHz ("48.000000MHz")
//   bmControls        bControlSize bytes when printed as one value; 1 byte each when indexed
//                     ("bmControls( 0)", extension units print one byte per line)
//   bmaControls( n)   bControlSize bytes each
//   bMaxBurst         not an endpoint field: lsusb folds the SuperSpeed endpoint companion into
//                     the endpoint; it is rebuilt as a companion descriptor (6 bytes, type 0x30)
//                     after the endpoint, with bmAttributes and wBytesPerInterval 0 (not printed)
//   MaxPower          printed in mA without a prefix: not rebuilt (the parser does not read it)
#include "tests/drivers/usb/lsusb_descriptor_text.hpp"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace respgate::uvc::test {

namespace {

struct Field {
  std::string name;
  std::string value;
};

std::string_view trim_left(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  return s;
}

bool starts_block(std::string_view line) { return line.ends_with("Descriptor:") || line == "Interface Association:"; }

// A field name: a Hungarian prefix, then a capital letter (lsusb's explanations never match).
bool is_field_name(std::string_view name) {
  for (std::string_view prefix : {"bcd", "bma", "bm", "ba", "b", "dw", "w", "guid", "id", "i"}) {
    if (name.size() > prefix.size() && name.starts_with(prefix) &&
        std::isupper(static_cast<unsigned char>(name[prefix.size()]))) {
      return true;
    }
  }
  return false;
}

// "baInterfaceNr( 0)       1" -> {"baInterfaceNr( 0)", "1"}.
std::optional<Field> split_field(std::string_view line) {
  std::size_t name_end = line.find_first_of(" \t");
  if (name_end == std::string_view::npos) return std::nullopt;
  const std::size_t open = line.find('(');
  if (open != std::string_view::npos && open < name_end) {
    const std::size_t close = line.find(')', open);
    if (close == std::string_view::npos) return std::nullopt;
    name_end = close + 1;
  }
  const std::string_view name = line.substr(0, name_end);
  if (!is_field_name(name)) return std::nullopt;
  std::string_view rest = trim_left(line.substr(name_end));
  const std::size_t value_end = rest.find_first_of(" \t");
  return Field{std::string(name), std::string(rest.substr(0, value_end))};
}

unsigned long long parse_number(const std::string& text) {
  std::size_t used = 0;
  const unsigned long long value = std::stoull(text, &used, 0);
  if (used != text.size()) throw std::runtime_error("not a number: " + text);
  return value;
}

// "1.50" -> 0x0150.
unsigned parse_bcd(const std::string& text) {
  const std::size_t dot = text.find('.');
  if (dot == std::string::npos) throw std::runtime_error("not a BCD version: " + text);
  return static_cast<unsigned>(std::stoul(text.substr(0, dot), nullptr, 16) << 8 |
                               std::stoul(text.substr(dot + 1), nullptr, 16));
}

// "{2036315a-0000-0010-8000-00aa00389b71}": the first three groups are printed little endian.
std::vector<std::uint8_t> parse_guid(const std::string& text) {
  std::string hex;
  for (char c : text) {
    if (std::isxdigit(static_cast<unsigned char>(c))) hex.push_back(c);
  }
  if (hex.size() != 32) throw std::runtime_error("not a GUID: " + text);
  std::vector<std::uint8_t> printed;
  for (std::size_t i = 0; i < 32; i += 2) {
    printed.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
  }
  return {printed[3], printed[2], printed[1],  printed[0],  printed[5],  printed[4],  printed[7],  printed[6],
          printed[8], printed[9], printed[10], printed[11], printed[12], printed[13], printed[14], printed[15]};
}

void append_le(std::vector<std::uint8_t>& out, unsigned long long value, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) out.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

class BlockBuilder {
 public:
  void add(const Field& f) {
    if (f.name == "bMaxBurst") {
      companion_burst_ = static_cast<std::uint8_t>(parse_number(f.value));
      return;
    }
    if (f.name == "bControlSize") control_size_ = parse_number(f.value);
    if (f.name.starts_with("guid")) {
      const auto guid = parse_guid(f.value);
      bytes_.insert(bytes_.end(), guid.begin(), guid.end());
    } else if (f.name.starts_with("bcd")) {
      append_le(bytes_, parse_bcd(f.value), 2);
    } else if (f.name == "dwClockFrequency") {
      append_le(bytes_, static_cast<unsigned long long>(std::strtod(f.value.c_str(), nullptr) * 1e6 + 0.5), 4);
    } else {
      append_le(bytes_, parse_number(f.value), size_of(f.name));
    }
  }

  void finish(RebuiltConfiguration& out) {
    if (bytes_.size() < 2) throw std::runtime_error("a descriptor without bLength and bDescriptorType");
    const std::size_t length = bytes_[0];
    if (bytes_.size() > length) {
      throw std::runtime_error("fields of a descriptor (type " + std::to_string(bytes_[1]) + ") take " +
                               std::to_string(bytes_.size()) + " bytes, bLength is " + std::to_string(length));
    }
    out.descriptors.push_back(
        {out.bytes.size(), bytes_[1], bytes_.size() > 2 ? bytes_[2] : std::uint8_t{0}, bytes_.size()});
    bytes_.resize(length, 0);
    out.bytes.insert(out.bytes.end(), bytes_.begin(), bytes_.end());
    if (companion_burst_) {
      out.descriptors.push_back({out.bytes.size(), 0x30, 0, 3});
      out.bytes.insert(out.bytes.end(), {6, 0x30, *companion_burst_, 0, 0, 0});
    }
  }

 private:
  [[nodiscard]] std::size_t size_of(const std::string& name) const {
    if (name == "bmControls" || name.starts_with("bmaControls")) return control_size_;
    if (name.starts_with("dw")) return 4;
    if (name.starts_with("w") || name.starts_with("id")) return 2;
    return 1;
  }

  std::vector<std::uint8_t> bytes_;
  std::size_t control_size_ = 1;
  std::optional<std::uint8_t> companion_burst_;
};

}  // namespace

RebuiltConfiguration rebuild_configuration_from_lsusb(std::string_view text) {
  RebuiltConfiguration out;
  std::optional<BlockBuilder> block;
  std::istringstream lines{std::string(text)};
  for (std::string raw; std::getline(lines, raw);) {
    const std::string_view line = trim_left(raw);
    if (line.empty() || line.front() == '#') continue;
    if (starts_block(line)) {
      if (block) block->finish(out);
      block.emplace();
      continue;
    }
    if (!block) continue;
    if (const auto field = split_field(line)) block->add(*field);
  }
  if (block) block->finish(out);
  if (out.bytes.size() < 4 || out.bytes[1] != 0x02) throw std::runtime_error("no configuration descriptor first");
  out.bytes[2] = static_cast<std::uint8_t>(out.bytes.size() & 0xff);
  out.bytes[3] = static_cast<std::uint8_t>(out.bytes.size() >> 8);
  return out;
}

std::string read_descriptor_dump(const std::string& file_name) {
  const char* source_dir = std::getenv("RESPGATE_SOURCE_DIR");
  if (source_dir == nullptr) throw std::runtime_error("RESPGATE_SOURCE_DIR is not set (run through ctest)");
  const std::string path = std::string(source_dir) + "/tests/drivers/usb/descriptors/" + file_name;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace respgate::uvc::test
