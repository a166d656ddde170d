# The whole pipeline on simulated sessions of up to a minute or so: too slow for the sanitizer run.
respgate_add_test(test_pipeline SOURCES test_events.cpp test_pipeline.cpp LIBS respgate_drivers respgate_pipeline TIMEOUT 300)
