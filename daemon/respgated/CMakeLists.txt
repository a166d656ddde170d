# respgated: the library holds everything but main(), so tests can use the pieces.
add_library(respgated_lib STATIC
  acquisition_loop.cpp
  command_loop.cpp
  command_record.cpp
  recorded_commands.cpp
  commands.cpp
  config.cpp
  couch_check_loop.cpp
  daemon.cpp
  effective_config.cpp
  dds_messages.cpp
  duplicate_daemon.cpp
  health_report.cpp
  latency_window.cpp
  loop_thread.cpp
  processing_loop.cpp
  publisher_loop.cpp
  realtime.cpp
  recorder_loop.cpp
  session_retention.cpp
  signals_record.cpp
  supervision.cpp
)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED)
target_link_libraries(respgated_lib
  PUBLIC respgate_core respgate_wakeup respgate_drivers respgate_replay respgate_uvc_source respgate_usb_libusb respgate_recording respgate_ipc tomlplusplus::tomlplusplus spdlog::spdlog Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto respgate_warnings)

add_executable(respgated main.cpp command_line.cpp service.cpp)
target_link_libraries(respgated PRIVATE respgated_lib respgate_tool_common PkgConfig::SYSTEMD respgate_warnings)
install(TARGETS respgated RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
