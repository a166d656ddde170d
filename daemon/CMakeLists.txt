# What the four tools share (daemon/common, header-only): the command-line conventions, the
# exit codes, the DDS domain choice, and the project's VERSION compiled in (version.hpp).
configure_file(common/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/generated/daemon/common/version.hpp" @ONLY)
add_library(respgate_tool_common INTERFACE)
target_include_directories(respgate_tool_common INTERFACE "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(respgate_tool_common INTERFACE CLI11::CLI11)

add_subdirectory(respgated)
add_subdirectory(respgatectl)
add_subdirectory(respgate-calibrate)
add_subdirectory(respgate-linac)
