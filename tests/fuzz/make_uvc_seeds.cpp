// Writes the seed corpus of fuzz_uvc_payload: well-formed streams (frames in several payloads,
// FID toggling, PTS and SCR, vendor header bytes) and the faults the assembler handles (an
// early FID toggle, a missing EOF, an error bit, a stall, a disconnect, a bad header).
//   uvc_seeds DIR
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "drivers/usb/uvc_payload.hpp"
#include "tests/fuzz/uvc_fuzz_input.hpp"

using namespace respgate::uvc;

namespace {

using Bytes = std::vector<std::uint8_t>;

class Stream {
 public:
  explicit Stream(std::uint8_t format_byte) : bytes_{format_byte} {}

  void payload(bool fid, bool eof, std::size_t data_bytes, std::uint8_t extra_flags = 0, bool timestamps = true,
               std::size_t vendor_bytes = 0) {
    Bytes p{0, static_cast<std::uint8_t>(kUvcEndOfHeader | extra_flags | (fid ? kUvcFrameId : 0) |
                                         (eof ? kUvcEndOfFrame : 0) |
                                         (timestamps ? kUvcHasPresentationTime | kUvcHasSourceClock : 0))};
    if (timestamps) {
      for (int i = 0; i < 10; ++i) p.push_back(static_cast<std::uint8_t>(clock_++));
    }
    for (std::size_t i = 0; i < vendor_bytes; ++i) p.push_back(0xA5);
    p[0] = static_cast<std::uint8_t>(p.size());
    for (std::size_t i = 0; i < data_bytes; ++i) p.push_back(static_cast<std::uint8_t>(i));
    bytes_.push_back(static_cast<std::uint8_t>(p.size()));
    bytes_.insert(bytes_.end(), p.begin(), p.end());
  }
  void raw(const Bytes& p) {
    bytes_.push_back(static_cast<std::uint8_t>(p.size()));
    bytes_.insert(bytes_.end(), p.begin(), p.end());
  }
  void event(std::uint8_t record) { bytes_.push_back(record); }
  [[nodiscard]] const Bytes& bytes() const { return bytes_; }

 private:
  Bytes bytes_;
  std::uint32_t clock_ = 1;
};

// Format byte 0x0B: 4 x 2 pixels Z16, 16 bytes a frame.
constexpr std::uint8_t kFormatByte = 0x0B;
constexpr std::size_t kFrameBytes = 16;

bool write(const std::string& dir, const std::string& name, const Bytes& bytes) {
  const std::string path = dir + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: uvc_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  if (std::system(("mkdir -p '" + dir + "'").c_str()) != 0) return 1;
  if (fuzz::format_from_byte(kFormatByte).frame_bytes() != kFrameBytes) return 1;

  std::vector<std::pair<std::string, Bytes>> seeds;
  {
    Stream s(kFormatByte);
    for (int f = 0; f < 4; ++f) {
      s.payload(f % 2, false, 6);
      s.payload(f % 2, false, 0);
      s.payload(f % 2, true, 10);
    }
    seeds.emplace_back("well_formed", s.bytes());
  }
  {
    Stream s(kFormatByte);
    s.payload(false, false, 8);
    s.payload(true, false, 8);  // early toggle
    s.payload(true, false, 8);
    s.payload(false, false, 16);  // no EOF, completed by the toggle
    s.payload(true, true, 16, 0, false, 3);
    seeds.emplace_back("toggle_and_no_eof", s.bytes());
  }
  {
    Stream s(kFormatByte);
    s.payload(false, false, 8);
    s.payload(false, false, 8, kUvcError);
    s.payload(false, true, 4);
    s.payload(true, false, 8);
    s.event(respgate::uvc::fuzz::kTransportGapRecord);
    s.payload(true, true, 8);
    s.payload(false, false, 12);
    s.event(respgate::uvc::fuzz::kDisconnectRecord);
    s.payload(false, true, 20);
    s.payload(true, true, 16, kUvcStillImage);
    s.raw({0x00, 0x80, 1});
    s.raw({0x0C, 0x8C, 1, 2});
    s.raw({0x02, 0x02, 1, 2});
    s.payload(true, true, 16);
    seeds.emplace_back("faults", s.bytes());
  }
  {
    Stream s(static_cast<std::uint8_t>(0x80 | 0x20 | 0x01));  // strict policy, 2 x 1 depth + amplitude interleaved
    s.payload(false, false, 8, 0, true, 2);
    s.payload(true, true, 16);
    seeds.emplace_back("strict_amplitude", s.bytes());
  }
  for (const auto& [name, bytes] : seeds) {
    if (!write(dir, name, bytes)) {
      std::fprintf(stderr, "uvc_seeds: cannot write %s/%s\n", dir.c_str(), name.c_str());
      return 1;
    }
  }
  return 0;
}
