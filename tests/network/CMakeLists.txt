# Multi-host fault test: every host in a network namespace of its own, Cyclone configured from
# config/site-cyclonedds.xml. Needs root (CI runs as root); skips (exit 77) where namespaces
# cannot be created. RESPGATE_NET_REPS (default 20) repetitions of each fault.
add_executable(decision-trace decision_trace.cpp)
target_link_libraries(decision-trace PRIVATE respgate_ipc CLI11::CLI11 respgate_warnings)

add_test(NAME test_network_faults COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_network_faults.sh)
set_tests_properties(test_network_faults PROPERTIES
  TIMEOUT 720
  SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE
  LABELS "integration;network"
  # The suite runs 3 repetitions of each fault (every one must hold the beam: the suite stays
  # under 30 minutes on a new machine); the README's table comes from the script's default of 20.
  ENVIRONMENT "RESPGATE_NET_REPS=3;RESPGATE_SOURCE_DIR=${CMAKE_SOURCE_DIR};RESPGATE_BINARY_DIR=${CMAKE_BINARY_DIR}")
