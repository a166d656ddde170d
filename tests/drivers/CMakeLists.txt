# tests/drivers
respgate_add_test(test_sim_phantom SOURCES test_sim_phantom.cpp LIBS respgate_drivers)
add_subdirectory(usb)
