#include "drivers/calibration/calibration_file.hpp"

#include <fstream>
#include <vector>

namespace respgate {

bool save_distance_calibration(const DistanceCalibration& calibration, const std::string& path, std::string& error) {
  const std::vector<std::uint8_t> bytes = calibration.to_bytes();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    error = "cannot open for writing";
    return false;
  }
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    error = "write failed";
    return false;
  }
  return true;
}

std::optional<DistanceCalibration> load_distance_calibration(const std::string& path, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot open the file";
    return std::nullopt;
  }
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  constexpr std::streamoff kMaxBytes = 256LL * 1024 * 1024;
  if (size < 0 || size > kMaxBytes) {
    error = size < 0 ? "cannot read the file" : "file too large for a distance calibration";
    return std::nullopt;
  }
  in.seekg(0, std::ios::beg);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) {
    error = "cannot read the file";
    return std::nullopt;
  }
  return DistanceCalibration::from_bytes(bytes, error);
}

}  // namespace respgate
