# libFuzzer targets of the recording reader and of the UVC payload parser and frame assembler: a
# project of its own, built with clang (the main build uses GCC, which has no libFuzzer).
#   cmake -S tests/fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=/usr/bin/clang++
#   cmake --build build/fuzz -j 2
#   tests/fuzz/run_fuzz.sh build/fuzz 30      # seeds from the writer, then 30 s of fuzzing
cmake_minimum_required(VERSION 3.25)
project(respgate_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: -DCMAKE_CXX_COMPILER=/usr/bin/clang++")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

get_filename_component(RESPGATE_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)  # core/camera/camera_model.hpp (a struct only is used)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(-O1 -gline-tables-only -Wall -Wextra -Werror)

# fuzz_target(NAME OBJECTS LIB SOURCES... [LIBS ...] [SEEDS EXE SEED_SOURCES...]): the sources
# under test as an object library LIB instrumented for coverage, the fuzzer NAME on it, and its
# seed writer SEEDS (built from SEED_SOURCES, linked with LIB).
function(fuzz_target name)
  cmake_parse_arguments(F "" "OBJECTS;SEEDS" "SOURCES;LIBS;SEED_SOURCES" ${ARGN})
  add_library(${F_OBJECTS} OBJECT ${F_SOURCES})
  target_include_directories(${F_OBJECTS} PUBLIC ${RESPGATE_ROOT})
  target_compile_options(${F_OBJECTS} PUBLIC ${sanitizers} -fsanitize=fuzzer-no-link)
  if(F_LIBS)
    target_link_libraries(${F_OBJECTS} PUBLIC ${F_LIBS})
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_OBJECTS})
  target_link_options(${name} PRIVATE ${sanitizers} -fsanitize=fuzzer)
  add_executable(${F_SEEDS} ${F_SEED_SOURCES})
  target_link_libraries(${F_SEEDS} PRIVATE ${F_OBJECTS})
  target_link_options(${F_SEEDS} PRIVATE ${sanitizers})
endfunction()

# The session format; its seeds come from the real writer.
fuzz_target(fuzz_recording_reader OBJECTS recording_fuzz_objects
  SOURCES ${RESPGATE_ROOT}/core/recording/recording_format.cpp
          ${RESPGATE_ROOT}/core/recording/recording_reader.cpp
          ${RESPGATE_ROOT}/core/recording/recording_writer.cpp
          ${RESPGATE_ROOT}/core/recording/camera_json.cpp
          ${RESPGATE_ROOT}/core/recording/json_fields.cpp
  LIBS Eigen3::Eigen ZLIB::ZLIB nlohmann_json::nlohmann_json
  SEEDS recording_seeds SEED_SOURCES make_seeds.cpp)

# The UVC payload parser and frame assembler (drivers/usb/): needs nothing beyond the standard library.
fuzz_target(fuzz_uvc_payload OBJECTS uvc_fuzz_objects
  SOURCES ${RESPGATE_ROOT}/drivers/usb/uvc_payload.cpp ${RESPGATE_ROOT}/drivers/usb/uvc_frame_assembler.cpp
  SEEDS uvc_seeds SEED_SOURCES make_uvc_seeds.cpp)

# The UVC descriptor parser (drivers/usb/uvc_descriptors.cpp), seeded with real cameras' bytes.
fuzz_target(fuzz_uvc_descriptors OBJECTS uvc_descriptor_fuzz_objects
  SOURCES ${RESPGATE_ROOT}/drivers/usb/uvc_descriptors.cpp ${RESPGATE_ROOT}/drivers/usb/uvc_pixel_formats.cpp
  SEEDS uvc_descriptor_seeds
  SEED_SOURCES make_uvc_descriptor_seeds.cpp ${RESPGATE_ROOT}/tests/drivers/usb/lsusb_descriptor_text.cpp)

# The UVC probe/commit block and negotiation (drivers/usb/uvc_probe_commit.cpp): a camera's answer
# to the probe, seeded with accepted and refused answers of each UVC version.
fuzz_target(fuzz_uvc_probe_commit OBJECTS uvc_probe_fuzz_objects
  SOURCES ${RESPGATE_ROOT}/drivers/usb/uvc_probe_commit.cpp ${RESPGATE_ROOT}/drivers/usb/uvc_descriptors.cpp
          ${RESPGATE_ROOT}/drivers/usb/uvc_pixel_formats.cpp
  SEEDS uvc_probe_seeds SEED_SOURCES make_uvc_probe_seeds.cpp)
