// Writes the seed corpus of fuzz_uvc_descriptors: the configuration bytes of the real cameras in
// tests/drivers/usb/descriptors/ (rebuilt from their lsusb dumps), each as a whole configuration
// (mode byte 0) and as the descriptors behind the header (mode byte 1).
//   uvc_descriptor_seeds DIR   (RESPGATE_SOURCE_DIR: the source tree)
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tests/drivers/usb/lsusb_descriptor_text.hpp"

namespace {

bool write_seed(const std::string& path, unsigned char mode, const std::vector<std::uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fputc(mode, f) != EOF && std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: uvc_descriptor_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  if (std::system(("mkdir -p '" + dir + "'").c_str()) != 0) return 1;
  for (const char* name : {"realsense_d421_depth.lsusb.txt", "realsense_d555_depth.lsusb.txt"}) {
    const auto rebuilt =
        respgate::uvc::test::rebuild_configuration_from_lsusb(respgate::uvc::test::read_descriptor_dump(name));
    const std::vector<std::uint8_t> behind_header(rebuilt.bytes.begin() + 9, rebuilt.bytes.end());
    if (!write_seed(dir + "/" + name + ".whole", 0, rebuilt.bytes) ||
        !write_seed(dir + "/" + name + ".behind_header", 1, behind_header)) {
      std::fprintf(stderr, "uvc_descriptor_seeds: cannot write in %s\n", dir.c_str());
      return 1;
    }
  }
  return 0;
}
