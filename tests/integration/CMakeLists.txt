# Integration tests: start the real binaries against a subscriber in the test.
respgate_add_test(test_end_to_end SOURCES test_end_to_end.cpp
  LIBS respgate_ipc respgate_drivers respgate_core TIMEOUT 180 LABELS integration)
add_dependencies(test_end_to_end respgated)

respgate_add_test(test_daemon_config SOURCES test_daemon_config.cpp
  LIBS respgated_lib respgate_test_sessions TIMEOUT 90)
add_dependencies(test_daemon_config respgated respgatectl respgate-sim-session)
respgate_add_test(test_effective_config SOURCES test_effective_config.cpp
  LIBS respgated_lib respgate_test_sessions TIMEOUT 60)
add_dependencies(test_effective_config respgated respgatectl respgate-sim-session)

respgate_add_test(test_watchdog SOURCES test_watchdog.cpp
  LIBS respgate_ipc respgate_core TIMEOUT 240 LABELS integration)
add_dependencies(test_watchdog respgated)

respgate_add_test(test_supervision SOURCES test_supervision.cpp LIBS respgated_lib TIMEOUT 30)

respgate_add_test(test_daemon_loops SOURCES test_daemon_loops.cpp LIBS respgated_lib TIMEOUT 30)

respgate_add_test(test_camera_lost SOURCES test_camera_lost.cpp
  LIBS respgate_ipc respgate_core TIMEOUT 180 LABELS integration)
add_dependencies(test_camera_lost respgated)

respgate_add_test(test_duplicate_daemon SOURCES test_duplicate_daemon.cpp
  LIBS respgate_ipc respgate_core TIMEOUT 120 LABELS integration)
add_dependencies(test_duplicate_daemon respgated)

respgate_add_test(test_linac_client SOURCES test_linac_client.cpp LIBS respgate_core TIMEOUT 90 LABELS integration)
add_dependencies(test_linac_client respgated respgate-linac)
# The LINAC side trusts only its room's daemon (writers, freezes, re-qualification), and every
# tool refuses non-finite numbers.
respgate_add_test(test_linac_trust SOURCES test_linac_trust.cpp LIBS respgate_ipc respgate_core TIMEOUT 300 LABELS integration)
add_dependencies(test_linac_trust respgated respgate-linac respgatectl respgate-calibrate)

respgate_add_test(test_couch_moved SOURCES test_couch_moved.cpp LIBS respgate_ipc respgate_core TIMEOUT 90 LABELS integration)
add_dependencies(test_couch_moved respgated)

# Operator commands: validation (pure) and end to end (daemon + respgatectl).
respgate_add_test(test_command_validation SOURCES test_command_validation.cpp LIBS respgated_lib TIMEOUT 30)

respgate_add_test(test_commands SOURCES test_commands.cpp
  LIBS respgate_ipc respgate_core TIMEOUT 180 LABELS integration)
add_dependencies(test_commands respgated respgatectl)

respgate_add_test(test_overrun SOURCES test_overrun.cpp LIBS respgate_ipc respgate_core TIMEOUT 90 LABELS integration)
add_dependencies(test_overrun respgated)
# It overloads the machine on purpose: never beside the timing-sensitive tests.
set_tests_properties(test_overrun PROPERTIES RUN_SERIAL TRUE)

# Recording and replay: session files through the daemon and respgatectl replay.
# Session-file helpers, compiled once (the JSON library is slow to compile).
find_package(nlohmann_json 3 REQUIRED)
add_library(respgate_test_sessions STATIC session_files.cpp)
target_link_libraries(respgate_test_sessions PUBLIC respgate_recording PRIVATE nlohmann_json::nlohmann_json respgate_warnings)
respgate_add_test(test_replay SOURCES test_replay.cpp
  LIBS respgate_ipc respgate_test_sessions respgate_core TIMEOUT 180 LABELS integration)
add_dependencies(test_replay respgated respgatectl respgate-sim-session)
respgate_add_test(test_recorder SOURCES test_recorder.cpp
  LIBS respgated_lib respgate_test_sessions TIMEOUT 60)
respgate_add_test(test_daemon_recording SOURCES test_daemon_recording.cpp
  LIBS respgate_ipc respgate_test_sessions respgate_core TIMEOUT 120 LABELS integration)
add_dependencies(test_daemon_recording respgated respgatectl)
# The soak runs RESPGATE_SOAK_SECONDS (default 30) of wall time, both cores busy: alone.
respgate_add_test(test_soak SOURCES test_soak.cpp
  LIBS respgate_test_sessions respgate_core TIMEOUT 600 LABELS integration soak)
add_dependencies(test_soak respgated respgatectl respgate-sim-session)
set_tests_properties(test_soak PROPERTIES RUN_SERIAL TRUE)

# Commands under a flood of 20,000 from 40 issuers: the operator's commands get through.
respgate_add_test(test_command_flood SOURCES test_command_flood.cpp
  LIBS respgate_ipc respgate_core Threads::Threads TIMEOUT 180 LABELS integration)
add_dependencies(test_command_flood respgated respgatectl)
set_tests_properties(test_command_flood PROPERTIES RUN_SERIAL TRUE)
respgate_add_test(test_command_replay SOURCES test_command_replay.cpp
  LIBS respgate_ipc respgate_test_sessions respgate_core TIMEOUT 240 LABELS integration)
add_dependencies(test_command_replay respgated respgatectl)
respgate_add_test(test_breath_hold_replay SOURCES test_breath_hold_replay.cpp
  LIBS respgate_ipc respgate_test_sessions respgate_core TIMEOUT 300 LABELS integration)
add_dependencies(test_breath_hold_replay respgated respgatectl)
# The live couch re-check on long fast replays of a static and a breathing phantom, 160x160 and
# 200x200 (RESPGATE_COUCH_REPLAY_MINUTES): no couch holds. Both cores busy: alone.
respgate_add_test(test_couch_recheck_replay SOURCES test_couch_recheck_replay.cpp
  LIBS respgate_test_sessions respgate_core TIMEOUT 900 LABELS integration soak)
add_dependencies(test_couch_recheck_replay respgated respgate-sim-session)
# The suite replays 5 minutes of session time per case (the README's table: 30 each).
set_tests_properties(test_couch_recheck_replay PROPERTIES RUN_SERIAL TRUE)
set_property(TEST test_couch_recheck_replay APPEND PROPERTY ENVIRONMENT "RESPGATE_COUCH_REPLAY_MINUTES=5")

# respgatectl devices: on this machine (no USB bus, or whatever bus it has) and its text for a
# real camera's descriptors.
respgate_add_test(test_respgatectl_devices
  SOURCES test_respgatectl_devices.cpp ${CMAKE_SOURCE_DIR}/daemon/respgatectl/devices_text.cpp
          ${CMAKE_SOURCE_DIR}/daemon/respgatectl/text.cpp
  LIBS respgate_usb_libusb respgate_lsusb_text respgate_core TIMEOUT 30 LABELS any-machine)
add_dependencies(test_respgatectl_devices respgatectl)
# The conventions of the four tools (docs/tools.md): --version, exit status, range errors,
# --json, the DDS domain.
find_package(nlohmann_json 3 REQUIRED)
respgate_add_test(test_tool_conventions SOURCES test_tool_conventions.cpp
  LIBS respgate_ipc nlohmann_json::nlohmann_json TIMEOUT 90 LABELS integration)
target_compile_definitions(test_tool_conventions PRIVATE RESPGATE_PROJECT_VERSION="${PROJECT_VERSION}")
add_dependencies(test_tool_conventions respgated respgatectl respgate-linac respgate-calibrate respgate-sim-session)
# The acquisition loop on the UVC frame source over a fake transport: unplug and replug.
respgate_add_test(test_uvc_acquisition SOURCES test_uvc_acquisition.cpp LIBS respgated_lib respgate_uvc_source TIMEOUT 60)

# respgatectl replay's progress line: on a pty, redrawn a few times a second; nothing without one.
add_test(NAME test_replay_progress
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_progress.py $<TARGET_FILE:respgatectl>
          $<TARGET_FILE:respgate-sim-session> ${CMAKE_CURRENT_BINARY_DIR}/replay_progress)
set_tests_properties(test_replay_progress PROPERTIES TIMEOUT 60 LABELS integration
  ENVIRONMENT "CYCLONEDDS_URI=${RESPGATE_LOOPBACK_URI}")
