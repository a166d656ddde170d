# core/: the domain, pure computation. Depends on Eigen only: no threads, DDS, sockets or I/O.
add_library(respgate_core STATIC
  beam_permit.cpp
  body_geometry.cpp
  breathing_analysis.cpp
  breathing_cycles.cpp
  camera_model.cpp
  couch_detection.cpp
  couch_monitor.cpp
  gate.cpp
  displacement_field.cpp
  distance_calibration.cpp
  filters/bilateral_filter.cpp
  filters/filter_chain.cpp
  filters/invalid_mask.cpp
  filters/mean_filter.cpp
  filters/temporal_average.cpp
  filters/temporal_variance.cpp
  hold_reasons.cpp
  periodicity_filter.cpp
  pixel_model.cpp
  pipeline.cpp
  plane_fit.cpp
  point_cloud.cpp
  ray_table.cpp
  signal_predictor.cpp
  region_displacement.cpp
  region_signals.cpp
  region_volume.cpp
  signal_smoother.cpp
  tof_decode.cpp
  window_limits.cpp
)
target_link_libraries(respgate_core PUBLIC Eigen3::Eigen PRIVATE respgate_warnings)
# The per-frame hot loops: -O3 vectorises them; without -ffast-math the results are the same.
set_source_files_properties(region_signals.cpp region_volume.cpp displacement_field.cpp pixel_model.cpp PROPERTIES COMPILE_OPTIONS "-O3")

# The session recording format (encoder, decoder): also pure computation, on bytes.
add_subdirectory(recording)
