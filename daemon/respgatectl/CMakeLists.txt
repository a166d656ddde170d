# respgatectl: the operator's and physicist's tool. One source file per subcommand
# (see command.hpp); the rest are small shared helpers.
add_executable(respgatectl
  commands.cpp
  devices.cpp
  devices_text.cpp
  export.cpp
  export_csv.cpp
  export_number.cpp
  export_rows.cpp
  export_vxp.cpp
  json_output.cpp
  main.cpp
  monitor.cpp
  replay.cpp
  replay_csv.cpp
  replay_progress.cpp
  status.cpp
  stop_signal.cpp
  text.cpp
)
find_package(nlohmann_json 3 REQUIRED)  # --json (docs/tools.md)
target_link_libraries(respgatectl PRIVATE respgated_lib respgate_replay respgate_usb_libusb respgate_ipc respgate_core
  respgate_tool_common nlohmann_json::nlohmann_json respgate_warnings)
install(TARGETS respgatectl RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
