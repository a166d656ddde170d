# Recording format tests: round trips, robustness (truncation at every byte, bit flips,
# garbage, absurd lengths), and an independent Python implementation both ways
# (independent_writer.py, run as /usr/bin/python3 with numpy). The libFuzzer target of the
# reader is a project of its own: tests/fuzz/.
find_package(nlohmann_json 3 REQUIRED)
respgate_add_test(test_recording SOURCES
  test_recording.cpp
  test_recording_robustness.cpp
  test_recording_interop.cpp
  LIBS respgate_recording nlohmann_json::nlohmann_json)
