# tests/systemd: checks systemd/ (unit, udev rule, sysusers/tmpfiles snippets) with
# systemd's own offline tools. A plain CTest test (not Catch2): the check is a shell
# script; it exits 77 when systemd-analyze is missing, which CTest reports as skipped.
find_program(RESPGATE_BASH bash)
if(NOT RESPGATE_BASH)
  message(STATUS "tests/systemd: bash not found, systemd_unit_verify not registered")
  return()
endif()

# systemd-analyze verify insists that ExecStart's binary exists, so the test points
# ExecStart of a temporary copy at the built daemon. Without the target (daemon not
# built in this tree) any existing executable serves: cmake itself.
if(TARGET respgated)
  set(respgate_verify_exec "$<TARGET_FILE:respgated>")
else()
  message(STATUS "tests/systemd: target respgated not defined, verifying the unit against ${CMAKE_COMMAND}")
  set(respgate_verify_exec "${CMAKE_COMMAND}")
endif()

set(respgate_systemd_dir "${CMAKE_SOURCE_DIR}/systemd")
add_test(NAME systemd_unit_verify
  COMMAND "${RESPGATE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/verify_systemd.sh"
    --unit "${respgate_systemd_dir}/respgated.service"
    --exec "${respgate_verify_exec}"
    --sysusers "${respgate_systemd_dir}/respgate.sysusers"
    --tmpfiles "${respgate_systemd_dir}/respgate.tmpfiles"
    --udev "${respgate_systemd_dir}/60-respgate-camera.rules")
set_tests_properties(systemd_unit_verify PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 60
  LABELS "systemd")

# The udev rule as built with -DRESPGATE_CAMERA_USB_ID: here with the id of the RealSense D421
# whose descriptors tests/drivers/usb/descriptors/ holds (8086:1155), checked against the unit.
include(${CMAKE_SOURCE_DIR}/cmake/respgate_camera_rule.cmake)
respgate_camera_rule(SOURCE "${respgate_systemd_dir}/60-respgate-camera.rules"
  OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/60-respgate-camera-8086-1155.rules" USB_ID 8086:1155)
add_test(NAME systemd_camera_rule_configured
  COMMAND "${RESPGATE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/verify_systemd.sh"
    --unit "${respgate_systemd_dir}/respgated.service"
    --exec "${respgate_verify_exec}"
    --udev "${CMAKE_CURRENT_BINARY_DIR}/60-respgate-camera-8086-1155.rules" --udev-id 8086:1155)
set_tests_properties(systemd_camera_rule_configured PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 60
  LABELS "systemd")

# respgate-linac's unit: the network client profile.
if(TARGET respgate-linac)
  set(respgate_linac_verify_exec "$<TARGET_FILE:respgate-linac>")
else()
  set(respgate_linac_verify_exec "${CMAKE_COMMAND}")
endif()
add_test(NAME systemd_linac_unit_verify
  COMMAND "${RESPGATE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/verify_systemd.sh" --profile linac
    --unit "${respgate_systemd_dir}/respgate-linac.service"
    --exec "${respgate_linac_verify_exec}")
set_tests_properties(systemd_linac_unit_verify PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 60
  LABELS "systemd")
