# Separate so that .ci/run can build and run it under ThreadSanitizer alone.
respgate_add_test(test_spsc_ring SOURCES test_spsc_ring.cpp LIBS respgate_rt Threads::Threads)
