# Every test is a Catch2 executable registered with CTest. Tests that start DDS get
# CYCLONEDDS_URI pointing at the project's loopback configuration (never the external NIC).
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(respgate_catch_main OBJECT catch_main.cpp)
target_link_libraries(respgate_catch_main PUBLIC Catch2::Catch2)

set(RESPGATE_LOOPBACK_URI "file://${CMAKE_SOURCE_DIR}/config/cyclonedds-loopback.xml")

# respgate_add_test(NAME SOURCES a.cpp b.cpp LIBS x y [LABELS l] [TIMEOUT s])
function(respgate_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE respgate_catch_main ${T_LIBS} respgate_warnings)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES
    TIMEOUT ${T_TIMEOUT}
    LABELS "${T_LABELS}"
    ENVIRONMENT "CYCLONEDDS_URI=${RESPGATE_LOOPBACK_URI};RESPGATE_SOURCE_DIR=${CMAKE_SOURCE_DIR};RESPGATE_BINARY_DIR=${CMAKE_BINARY_DIR}")
endfunction()

# Every C++ file as .clang-format says (skipped where clang-format is missing).
add_test(NAME source_format COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-format.sh)
set_tests_properties(source_format PROPERTIES SKIP_RETURN_CODE 77)

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(ipc)
add_subdirectory(systemd)
add_subdirectory(install)
add_subdirectory(integration)
add_subdirectory(bench)
add_subdirectory(eval)
add_subdirectory(recording)
add_subdirectory(tools)
add_subdirectory(security)
add_subdirectory(network)
add_subdirectory(python)
