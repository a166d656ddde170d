# core/: the domain, pure computation in stage folders (docs/architecture.md draws the graph).
# Each stage is its own library that links only the stages it declares; a build step checks
# every include of the stage's files against that list (cmake/check_stage_includes.cmake), so
# an upward include, an edge (drivers/, ipc/, daemon/) or an I/O or thread header fails the
# build. Depends on Eigen only (and the recording stage on zlib and nlohmann-json).

# respgate_stage(NAME SOURCES files... HEADERS files... DEPENDS stages...)
function(respgate_stage name)
  cmake_parse_arguments(STAGE "" "" "SOURCES;HEADERS;DEPENDS" ${ARGN})
  set(files "")
  foreach(f IN LISTS STAGE_SOURCES STAGE_HEADERS)
    list(APPEND files "${CMAKE_CURRENT_SOURCE_DIR}/${name}/${f}")
  endforeach()
  set(stamp "${CMAKE_CURRENT_BINARY_DIR}/${name}.layering")
  add_custom_command(OUTPUT "${stamp}"
    COMMAND ${CMAKE_COMMAND} -DSTAGE=${name} "-DALLOWED=${STAGE_DEPENDS}" "-DFILES=${files}" "-DSTAMP=${stamp}"
            -P "${PROJECT_SOURCE_DIR}/cmake/check_stage_includes.cmake"
    DEPENDS ${files} "${PROJECT_SOURCE_DIR}/cmake/check_stage_includes.cmake"
    COMMENT "core/${name}: checking its includes against its declared stages" VERBATIM)
  add_custom_target(respgate_${name}_layering DEPENDS "${stamp}")
  set(deps "")
  foreach(d IN LISTS STAGE_DEPENDS)
    list(APPEND deps respgate_${d})
  endforeach()
  if(STAGE_SOURCES)
    list(TRANSFORM STAGE_SOURCES PREPEND "${name}/")
    add_library(respgate_${name} STATIC ${STAGE_SOURCES})
    target_link_libraries(respgate_${name} PUBLIC ${deps} Eigen3::Eigen PRIVATE respgate_warnings)
  else()
    add_library(respgate_${name} INTERFACE)
    target_link_libraries(respgate_${name} INTERFACE ${deps} Eigen3::Eigen)
  endif()
  add_dependencies(respgate_${name} respgate_${name}_layering)
endfunction()

# Frames, the camera model and its rays.
respgate_stage(camera
  SOURCES camera_model.cpp model_difference.cpp ray_table.cpp
  HEADERS camera_model.hpp frame.hpp model_difference.hpp raw_phase_frame.hpp ray_table.hpp)
# Time-of-flight: raw correlation samples to distance, the distance calibration.
respgate_stage(tof
  SOURCES tof_decode.cpp distance_calibration.cpp
  HEADERS tof_decode.hpp distance_calibration.hpp
  DEPENDS camera)
# Depth image filters.
respgate_stage(filters
  SOURCES bilateral_filter.cpp binning.cpp filter_chain.cpp invalid_mask.cpp mean_filter.cpp temporal_average.cpp
          temporal_variance.cpp
  HEADERS bilateral_filter.hpp binning.hpp filter_chain.hpp invalid_mask.hpp mean_filter.hpp noise_model.hpp
          temporal_average.hpp temporal_variance.hpp
  DEPENDS camera)
# Point clouds and planes.
respgate_stage(geometry
  SOURCES point_cloud.cpp plane_fit.cpp
  HEADERS point_cloud.hpp plane_fit.hpp
  DEPENDS camera)
# The scene: the couch, the body's axes and regions.
respgate_stage(scene
  SOURCES couch_detection.cpp couch_monitor.cpp body_geometry.cpp
  HEADERS couch_detection.hpp couch_monitor.hpp body_geometry.hpp
  DEPENDS geometry camera)
# Per-region breathing signals and their analysis.
respgate_stage(signals
  SOURCES region_signals.cpp pixel_model.cpp region_displacement.cpp displacement_field.cpp region_volume.cpp
          signal_smoother.cpp breathing_analysis.cpp
  HEADERS region_signals.hpp pixel_model.hpp region_displacement.hpp displacement_field.hpp region_volume.hpp
          signal_smoother.hpp breathing_analysis.hpp
  DEPENDS scene geometry camera)
# The per-frame hot loops: -O3 vectorises them; without -ffast-math the results are the same.
set_source_files_properties(signals/region_signals.cpp signals/region_volume.cpp signals/displacement_field.cpp
                            signals/pixel_model.cpp PROPERTIES COMPILE_OPTIONS "-O3")
# Gating: cycles, periodicity, prediction, the gate, breath hold, hold reasons, window limits,
# the LINAC's beam permit, qualification and stalls.
respgate_stage(gating
  SOURCES breathing_cycles.cpp periodicity_filter.cpp signal_predictor.cpp gate.cpp gate_breath_hold.cpp
          breath_hold.cpp hold_reasons.cpp window_limits.cpp beam_permit.cpp
  HEADERS breathing_cycles.hpp periodicity_filter.hpp signal_predictor.hpp gate.hpp breath_hold.hpp
          hold_reasons.hpp window_limits.hpp beam_permit.hpp qualification.hpp stall_detector.hpp)
# One frame through every stage: filters, couch, regions, signals, gate.
respgate_stage(pipeline
  SOURCES pipeline.cpp
  HEADERS pipeline.hpp
  DEPENDS camera tof filters geometry scene signals gating)
# Real-time hand-offs: the lock-free ring and the frame pool.
respgate_stage(rt
  HEADERS spsc_ring.hpp frame_pool.hpp
  DEPENDS camera)

# The .rgrec session format (docs/recording-format.md), encoder and decoder: also pure
# computation, on bytes. zlib for CRC-32 (the format's CRC is zlib's), nlohmann-json for the JSON
# header and records.
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
respgate_stage(recording
  SOURCES recording_format.cpp recording_reader.cpp recording_writer.cpp camera_json.cpp json_fields.cpp
  HEADERS recording_format.hpp recording_reader.hpp recording_writer.hpp camera_json.hpp json_fields.hpp
  DEPENDS camera)
# nlohmann-json is public: camera_json.hpp and json_fields.hpp take and give its objects, for the
# files that embed the camera's JSON form (drivers/calibration/).
target_link_libraries(respgate_recording PRIVATE ZLIB::ZLIB PUBLIC nlohmann_json::nlohmann_json)

# Everything above, for the edges (drivers/, daemon/) and the tests.
add_library(respgate_core INTERFACE)
target_link_libraries(respgate_core INTERFACE respgate_camera respgate_tof respgate_filters respgate_geometry
                      respgate_scene respgate_signals respgate_gating respgate_pipeline respgate_rt)
