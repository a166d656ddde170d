# tests/ipc: the DDS wrappers and QoS on loopback (each case on its own domain id), and
# respgatectl end to end against in-test publishers.
respgate_add_test(test_ipc
  SOURCES
    test_basics.cpp
    test_round_trip.cpp
    test_decision_qos.cpp
    test_partitions.cpp
  LIBS respgate_ipc respgate_core)

find_package(nlohmann_json 3 REQUIRED)  # respgatectl's --json
respgate_add_test(test_respgatectl
  SOURCES test_respgatectl.cpp
  LIBS respgate_ipc respgate_core nlohmann_json::nlohmann_json)
target_compile_definitions(test_respgatectl PRIVATE
  RESPGATECTL_PATH="$<TARGET_FILE:respgatectl>")
add_dependencies(test_respgatectl respgatectl)

# Fallback for a manual run without CYCLONEDDS_URI: still loopback only (dds_test_env.hpp).
foreach(t test_ipc test_respgatectl)
  target_compile_definitions(${t} PRIVATE RESPGATE_TEST_LOOPBACK_URI="${RESPGATE_LOOPBACK_URI}")
endforeach()
