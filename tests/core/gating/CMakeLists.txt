respgate_add_test(test_beam_permit SOURCES test_beam_permit.cpp LIBS respgate_gating)
respgate_add_test(test_breathing_cycles SOURCES test_breathing_cycles.cpp LIBS respgate_gating)
respgate_add_test(test_gate SOURCES test_gate.cpp LIBS respgate_gating)
# A long randomised run through pipeline and gate (about a minute; not in the sanitizer run).
respgate_add_test(test_gating_safety SOURCES test_gating_safety.cpp LIBS respgate_drivers respgate_pipeline TIMEOUT 300)
respgate_add_test(test_shallow_and_odd_breathing SOURCES test_shallow_and_odd_breathing.cpp LIBS respgate_gating)
respgate_add_test(test_breath_to_breath_variation SOURCES test_breath_to_breath_variation.cpp LIBS respgate_gating)
respgate_add_test(test_breath_hold SOURCES test_breath_hold.cpp LIBS respgate_gating)
# The pipeline on the phantom's breath-hold session (about 4 minutes of frames, unpaced).
respgate_add_test(test_breath_hold_phantom SOURCES test_breath_hold_phantom.cpp LIBS respgate_drivers respgate_pipeline TIMEOUT 300)
