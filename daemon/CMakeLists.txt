add_subdirectory(respgated)
add_subdirectory(respgatectl)
add_subdirectory(respgate-calibrate)
add_subdirectory(respgate-linac)
