# respgate-eval: accuracy of the signals against the phantom's ground truth (issue 3's table).
add_executable(respgate-eval eval_accuracy.cpp)
target_link_libraries(respgate-eval PRIVATE respgate_drivers respgate_core respgate_warnings)
