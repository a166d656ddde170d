# respgate-linac: the LINAC side's beam permit (a program of its own).
add_executable(respgate-linac main.cpp decision_log.cpp interlock_output.cpp liveliness_events.cpp)
target_link_libraries(respgate-linac PRIVATE respgate_core respgate_wakeup respgate_ipc respgate_tool_common PkgConfig::SYSTEMD respgate_warnings)
install(TARGETS respgate-linac RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
