# ToF decode, raw-sample phantom, distance calibration (and its file).
respgate_add_test(test_tof SOURCES test_tof.cpp LIBS respgate_drivers respgate_tof)
