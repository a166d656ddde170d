# tests/drivers
respgate_add_test(test_sim_phantom SOURCES test_sim_phantom.cpp LIBS respgate_drivers)
respgate_add_test(test_breathing_waveform SOURCES test_breathing_waveform.cpp LIBS respgate_drivers TIMEOUT 30)
respgate_add_test(test_replay_source SOURCES test_replay_source.cpp LIBS respgate_replay)
add_subdirectory(usb)
