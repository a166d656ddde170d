# respgatectl: the operator's and physicist's tool. One source file per subcommand
# (see command.hpp); the rest are small shared helpers.
add_executable(respgatectl
  commands.cpp
  devices.cpp
  devices_text.cpp
  main.cpp
  monitor.cpp
  replay.cpp
  replay_csv.cpp
  replay_progress.cpp
  status.cpp
  stop_signal.cpp
  text.cpp
)
target_link_libraries(respgatectl PRIVATE respgated_lib respgate_replay respgate_usb_libusb respgate_ipc respgate_core CLI11::CLI11 respgate_warnings)
install(TARGETS respgatectl RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
