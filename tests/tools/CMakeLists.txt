# Tools the tests use (and commissioning can): a session file of the simulated phantom.
add_executable(respgate-sim-session sim_session.cpp)
target_link_libraries(respgate-sim-session PRIVATE respgate_drivers respgate_recording CLI11::CLI11 respgate_warnings)
