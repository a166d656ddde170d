respgate_add_test(test_core SOURCES
  test_couch_detection.cpp
  test_couch_recheck.cpp
  test_pixel_model.cpp
  test_ray_table.cpp
  test_region_displacement.cpp
  test_region_signals.cpp
  test_region_volume.cpp
  test_signal_smoother.cpp
  LIBS respgate_drivers respgate_core)

# The whole pipeline on simulated sessions of up to a minute or so: too slow for the sanitizer run.
respgate_add_test(test_pipeline SOURCES
  test_events.cpp
  test_pipeline.cpp
  LIBS respgate_drivers respgate_core TIMEOUT 300)

respgate_add_test(test_filters SOURCES test_filters.cpp LIBS respgate_drivers respgate_core)

# ToF decode, raw-sample phantom, distance calibration.
respgate_add_test(test_tof SOURCES test_tof.cpp LIBS respgate_drivers respgate_core)

# Separate so that .ci/run can build and run it under ThreadSanitizer alone.
respgate_add_test(test_spsc_ring SOURCES test_spsc_ring.cpp LIBS respgate_core Threads::Threads)

respgate_add_test(test_beam_permit SOURCES test_beam_permit.cpp LIBS respgate_core)

# Regions, exact clipping, per-region quality, breathing type, region configuration.
respgate_add_test(test_regions SOURCES test_regions.cpp LIBS respgate_drivers respgate_core respgated_lib)

respgate_add_test(test_breathing_cycles SOURCES test_breathing_cycles.cpp LIBS respgate_core)

respgate_add_test(test_gate SOURCES test_gate.cpp LIBS respgate_core)

# A long randomised run through pipeline and gate (about a minute; not in the sanitizer run).
respgate_add_test(test_gating_safety SOURCES test_gating_safety.cpp LIBS respgate_drivers respgate_core TIMEOUT 300)
