respgate_add_test(test_region_signals SOURCES test_region_signals.cpp LIBS respgate_drivers respgate_signals)
# Regions, exact clipping, per-region quality, breathing type, region configuration (the last
# from respgated's configuration).
respgate_add_test(test_regions SOURCES test_regions.cpp LIBS respgate_drivers respgate_core respgated_lib)
