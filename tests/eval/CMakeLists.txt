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
target_link_libraries(respgate-eval-availability PRIVATE respgate_drivers respgate_core respgate_warnings)
respgate_add_test(test_availability_truth SOURCES test_availability_truth.cpp availability_truth.cpp
  LIBS respgate_drivers TIMEOUT 30)
