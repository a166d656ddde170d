// Writes the seed corpus of fuzz_uvc_probe_commit: for each UVC version, the answer a camera
// that accepts the probe gives (the D421's 848x480 Z16 at 30 Hz), and the answers the
// negotiation refuses (another format, an interval not offered, too small a frame, no payload
// size, a short block).
//   uvc_probe_seeds DIR
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "drivers/usb/uvc_probe_commit.hpp"

using namespace respgate::uvc;

namespace {

bool write_seed(const std::string& path, std::uint8_t version, const std::vector<std::uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fputc(version, f) != EOF && std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: uvc_probe_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  if (std::system(("mkdir -p '" + dir + "'").c_str()) != 0) return 1;
  UvcProbeCommitBlock accepted;
  accepted.hint_bits = kUvcHintFrameIntervalFixed;
  accepted.format_index = 1;
  accepted.frame_index = 7;
  accepted.frame_interval_100ns = 333333;
  accepted.max_video_frame_bytes = 848 * 480 * 2;
  accepted.max_payload_transfer_bytes = 16384;
  accepted.clock_frequency_hz = 48'000'000;
  struct Variant {
    const char* name;
    void (*change)(UvcProbeCommitBlock&);
    std::size_t cut_bytes;
  };
  const Variant variants[] = {
      {"accepted", [](UvcProbeCommitBlock&) {}, 0},
      {"other_format", [](UvcProbeCommitBlock& b) { b.format_index = 2; }, 0},
      {"interval_not_offered", [](UvcProbeCommitBlock& b) { b.frame_interval_100ns = 500000; }, 0},
      {"interval_moved", [](UvcProbeCommitBlock& b) { b.frame_interval_100ns = 666666; }, 0},
      {"frame_too_small", [](UvcProbeCommitBlock& b) { b.max_video_frame_bytes = 1000; }, 0},
      {"no_payload_size", [](UvcProbeCommitBlock& b) { b.max_payload_transfer_bytes = 0; }, 0},
      {"short", [](UvcProbeCommitBlock&) {}, 8},
  };
  const std::size_t lengths[] = {kUvcProbeLength10Bytes, kUvcProbeLength11Bytes, kUvcProbeLength15Bytes};
  for (std::uint8_t version = 0; version < 3; ++version) {
    for (const Variant& v : variants) {
      UvcProbeCommitBlock b = accepted;
      v.change(b);
      std::vector<std::uint8_t> bytes(lengths[version], 0);
      if (!encode_uvc_probe_commit(b, bytes)) return 1;
      bytes.resize(bytes.size() - v.cut_bytes);
      if (!write_seed(dir + "/" + v.name + "_" + std::to_string(lengths[version]), version, bytes)) {
        std::fprintf(stderr, "uvc_probe_seeds: cannot write in %s\n", dir.c_str());
        return 1;
      }
    }
  }
  return 0;
}
