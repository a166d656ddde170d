cmake_minimum_required(VERSION 3.25)
# C is needed: idlc generates C sources for the DDS types (see ipc/).
project(respgate VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Install destinations relative to the prefix (bin, share, etc): see config/ and systemd/.
include(GNUInstallDirs)

# Warnings are errors in the presets (CMakePresets.json) and so in CI, not by default: a site
# building a release with another compiler version must not fail on a warning that version adds.
option(RESPGATE_WERROR "Treat warnings as errors (ON in every preset)" OFF)
option(RESPGATE_BUILD_TESTS "Build the tests" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CycloneDDS REQUIRED)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(Threads REQUIRED)

# Warnings for our own targets only (generated C from idlc is compiled without -Werror).
add_library(respgate_warnings INTERFACE)
target_compile_options(respgate_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual>
  $<$<AND:$<BOOL:${RESPGATE_WERROR}>,$<COMPILE_LANGUAGE:CXX>>:-Werror>)

# The repository root is the include root: #include "core/camera/frame.hpp".
include_directories(${CMAKE_SOURCE_DIR})

add_subdirectory(idl)
add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(ipc)
add_subdirectory(daemon)
add_subdirectory(systemd)
add_subdirectory(config)
add_subdirectory(man)
# The site's DDS Security PKI on a host that has only the package (README "Deploying").
install(PROGRAMS scripts/site-pki.sh DESTINATION "${CMAKE_INSTALL_BINDIR}" RENAME respgate-site-pki)
# find_package(respgate) for integrators (respgate::wire), and `cpack -G DEB`.
include(cmake/package.cmake)
include(cmake/debian.cmake)

if(RESPGATE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
