# respgate-eval: accuracy of the signals against the phantom's ground truth (the dissertation's table).
add_executable(respgate-eval eval_accuracy.cpp)
target_link_libraries(respgate-eval PRIVATE respgate_drivers respgate_core respgate_warnings)

# Prediction error of the gate's latency compensation on recorded breathing traces.
add_executable(respgate-eval-prediction eval_prediction.cpp)
target_link_libraries(respgate-eval-prediction PRIVATE respgate_drivers respgate_core respgate_warnings)

# Duty cycle and residual motion inside the gate, on a regular phantom session.
add_executable(respgate-eval-gating eval_gating.cpp)
target_link_libraries(respgate-eval-gating PRIVATE respgate_drivers respgate_core respgate_warnings)

# Gating availability: beam-on share against the achievable share, on recorded traces played by
# the phantom and a synthetic grid of amplitudes, rates and dwells (not a CTest test: minutes).
add_executable(respgate-eval-availability eval_availability.cpp availability_truth.cpp)
target_link_libraries(respgate-eval-availability PRIVATE respgated_lib respgate_drivers respgate_core respgate_warnings)
respgate_add_test(test_availability_truth SOURCES test_availability_truth.cpp availability_truth.cpp
  LIBS respgate_drivers TIMEOUT 30)
# A gate configuration it cannot use is refused with the key and the reason, before any run.
add_test(NAME eval_availability_refuses_a_bad_gate_config
  COMMAND respgate-eval-availability --gate-config ${CMAKE_CURRENT_SOURCE_DIR}/out_of_range_gate.toml)
set_tests_properties(eval_availability_refuses_a_bad_gate_config PROPERTIES
  PASS_REGULAR_EXPRESSION "gate.max_amplitude_deviation: value 9 is outside" TIMEOUT 30
  ENVIRONMENT "CYCLONEDDS_URI=${RESPGATE_LOOPBACK_URI}")
