respgate_add_test(test_region_signals SOURCES test_region_signals.cpp LIBS respgate_drivers respgate_signals)
# The region signals' parts: per-pixel model, displacement and its field, volume with clipping,
# smoothing.
respgate_add_test(test_region_signal_parts SOURCES test_pixel_model.cpp test_region_displacement.cpp
                  test_region_volume.cpp test_signal_smoother.cpp LIBS respgate_drivers respgate_signals)
# Regions, exact clipping, per-region quality, breathing type, region configuration (the last
# from respgated's configuration).
respgate_add_test(test_regions SOURCES test_regions.cpp LIBS respgate_drivers respgate_core respgated_lib)
