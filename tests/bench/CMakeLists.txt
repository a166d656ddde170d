# Benchmarks print figures; they are built with the tests but not run by CTest.
add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE respgate_drivers respgate_core respgate_warnings)
