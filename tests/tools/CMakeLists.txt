# Tools the tests use (and commissioning can): a session file of the simulated phantom.
add_executable(respgate-sim-session sim_session.cpp)
target_link_libraries(respgate-sim-session PRIVATE respgate_drivers respgate_recording CLI11::CLI11 respgate_warnings)

# respgate-calibrate optical against simulated checkerboard views of known optics.
respgate_add_test(test_optical_calibration SOURCES test_optical_calibration.cpp
  LIBS respgate_drivers respgate_recording TIMEOUT 120)
add_dependencies(test_optical_calibration respgate-calibrate)

# respgate-calibrate from recorded board sessions (respgate-sim-session --board-distance-mm)
# against the calibration computed directly on the simulator.
respgate_add_test(test_distance_calibration_sessions SOURCES test_distance_calibration_sessions.cpp
  LIBS respgate_drivers respgate_replay TIMEOUT 120)
add_dependencies(test_distance_calibration_sessions respgate-calibrate respgate-sim-session)
