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

# The format, instrumented for coverage; linked into the fuzzer and into the seed writer.
add_library(recording_fuzz_objects OBJECT
  ${RESPGATE_ROOT}/core/recording/recording_format.cpp
  ${RESPGATE_ROOT}/core/recording/recording_reader.cpp
  ${RESPGATE_ROOT}/core/recording/recording_writer.cpp)
target_include_directories(recording_fuzz_objects PUBLIC ${RESPGATE_ROOT})
target_compile_options(recording_fuzz_objects PUBLIC ${sanitizers} -fsanitize=fuzzer-no-link)
target_link_libraries(recording_fuzz_objects PUBLIC Eigen3::Eigen ZLIB::ZLIB nlohmann_json::nlohmann_json)

add_executable(fuzz_recording_reader fuzz_recording_reader.cpp)
target_link_libraries(fuzz_recording_reader PRIVATE recording_fuzz_objects)
target_link_options(fuzz_recording_reader PRIVATE ${sanitizers} -fsanitize=fuzzer)

add_executable(recording_seeds make_seeds.cpp)
target_link_libraries(recording_seeds PRIVATE recording_fuzz_objects)
target_link_options(recording_seeds PRIVATE ${sanitizers})

# The UVC payload parser and frame assembler (drivers/usb/): needs nothing beyond the standard library.
add_library(uvc_fuzz_objects OBJECT
  ${RESPGATE_ROOT}/drivers/usb/uvc_payload.cpp
  ${RESPGATE_ROOT}/drivers/usb/uvc_frame_assembler.cpp)
target_include_directories(uvc_fuzz_objects PUBLIC ${RESPGATE_ROOT})
target_compile_options(uvc_fuzz_objects PUBLIC ${sanitizers} -fsanitize=fuzzer-no-link)

add_executable(fuzz_uvc_payload fuzz_uvc_payload.cpp)
target_link_libraries(fuzz_uvc_payload PRIVATE uvc_fuzz_objects)
target_link_options(fuzz_uvc_payload PRIVATE ${sanitizers} -fsanitize=fuzzer)

add_executable(uvc_seeds make_uvc_seeds.cpp)
target_link_libraries(uvc_seeds PRIVATE uvc_fuzz_objects)
target_link_options(uvc_seeds PRIVATE ${sanitizers})

# The UVC descriptor parser (drivers/usb/uvc_descriptors.cpp), seeded with real cameras' bytes.
add_library(uvc_descriptor_fuzz_objects OBJECT
  ${RESPGATE_ROOT}/drivers/usb/uvc_descriptors.cpp
  ${RESPGATE_ROOT}/drivers/usb/uvc_pixel_formats.cpp)
target_include_directories(uvc_descriptor_fuzz_objects PUBLIC ${RESPGATE_ROOT})
target_compile_options(uvc_descriptor_fuzz_objects PUBLIC ${sanitizers} -fsanitize=fuzzer-no-link)

add_executable(fuzz_uvc_descriptors fuzz_uvc_descriptors.cpp)
target_link_libraries(fuzz_uvc_descriptors PRIVATE uvc_descriptor_fuzz_objects)
target_link_options(fuzz_uvc_descriptors PRIVATE ${sanitizers} -fsanitize=fuzzer)

add_executable(uvc_descriptor_seeds make_uvc_descriptor_seeds.cpp ${RESPGATE_ROOT}/tests/drivers/usb/lsusb_descriptor_text.cpp)
target_include_directories(uvc_descriptor_seeds PRIVATE ${RESPGATE_ROOT})
target_compile_options(uvc_descriptor_seeds PRIVATE ${sanitizers})
target_link_options(uvc_descriptor_seeds PRIVATE ${sanitizers})
