add_subdirectory(respgated)
add_subdirectory(respgatectl)
