# core/recording/: the .rgrec session format (docs/recording-format.md).
# zlib for CRC-32 (the spec's CRC is zlib's), nlohmann-json for the JSON header and records.
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(respgate_recording STATIC
  recording_format.cpp
  recording_reader.cpp
  recording_writer.cpp
)
target_link_libraries(respgate_recording PUBLIC respgate_core PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json respgate_warnings)
