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
  main.cpp
  monitor.cpp
  replay.cpp
  replay_csv.cpp
  status.cpp
  stop_signal.cpp
  text.cpp
)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(respgatectl PRIVATE nlohmann_json::nlohmann_json respgated_lib respgate_replay respgate_usb_libusb respgate_ipc respgate_core CLI11::CLI11 respgate_warnings)
install(TARGETS respgatectl RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
