# respgate-calibrate: builds the distance calibration file.
add_executable(respgate-calibrate main.cpp)
target_link_libraries(respgate-calibrate PRIVATE respgate_drivers respgate_core CLI11::CLI11 respgate_warnings)
install(TARGETS respgate-calibrate RUNTIME DESTINATION bin)
