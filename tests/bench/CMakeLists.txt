# Benchmarks print figures; they are built with the tests but not run by CTest.
add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE respgate_drivers respgate_core respgate_warnings)
# Depth filters: time per filter, flying pixels removed, signals with and without.
add_executable(bench_filters bench_filters.cpp)
target_link_libraries(bench_filters PRIVATE respgate_drivers respgate_core respgate_warnings)
# Distance calibration on the phantom, with and without.
add_executable(bench_calibration bench_calibration.cpp)
target_link_libraries(bench_calibration PRIVATE respgate_drivers respgate_core respgate_warnings)
# Time of each pipeline stage (median, p99) per resolution, share of the frame period, and a
# no-allocation check of the steady-state process().
add_executable(bench_stages bench_stages.cpp)
target_link_libraries(bench_stages PRIVATE respgate_drivers respgate_core respgate_warnings)
# The couch re-check on the phantom's filtered and raw frames: misses, false moves, shift, tilt.
add_executable(bench_couch_recheck bench_couch_recheck.cpp)
target_link_libraries(bench_couch_recheck PRIVATE respgate_drivers respgate_core respgate_warnings)
# End-to-end latency of the real daemon on the phantom: capture to decision written to DDS and
# to decision received by a subscriber on this host, histogram with p50/p99/max per frame
# rate. Needs respgated built; run inside the loopback namespace (README, "Latency").
add_executable(bench_decision_latency bench_decision_latency.cpp)
target_link_libraries(bench_decision_latency PRIVATE respgate_ipc respgate_warnings)
target_compile_definitions(bench_decision_latency PRIVATE RESPGATE_BENCH_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(bench_decision_latency respgated)
