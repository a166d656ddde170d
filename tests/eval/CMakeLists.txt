# respgate-eval: accuracy of the signals against the phantom's ground truth (issue 3's table).
add_executable(respgate-eval eval_accuracy.cpp)
target_link_libraries(respgate-eval PRIVATE respgate_drivers respgate_core respgate_warnings)

# Prediction error of the gate's latency compensation on real traces (issue 4).
add_executable(respgate-eval-prediction eval_prediction.cpp)
target_link_libraries(respgate-eval-prediction PRIVATE respgate_drivers respgate_core respgate_warnings)

# Duty cycle and residual motion inside the gate (issue 4).
add_executable(respgate-eval-gating eval_gating.cpp)
target_link_libraries(respgate-eval-gating PRIVATE respgate_drivers respgate_core respgate_warnings)
