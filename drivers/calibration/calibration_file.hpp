#pragma once
// Distance calibration tables on disk (the format is DistanceCalibration's, see
// core/tof/distance_calibration.hpp; core/ computes on bytes, this edge reads and writes them).
#include <optional>
#include <string>

#include "core/tof/distance_calibration.hpp"

namespace respgate {

// Writes the table to path (replacing the file). False, with error set, on failure.
[[nodiscard]] bool save_distance_calibration(const DistanceCalibration& calibration, const std::string& path,
                                             std::string& error);
// Reads and checks a table. nullopt, with error naming the problem, on failure.
[[nodiscard]] std::optional<DistanceCalibration> load_distance_calibration(const std::string& path, std::string& error);

}  // namespace respgate
