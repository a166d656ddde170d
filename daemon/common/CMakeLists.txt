# What more than one of the daemon's programs uses: the futex wake-up of a consumer thread.
add_library(respgate_daemon_common STATIC wakeup.cpp)
target_link_libraries(respgate_daemon_common PRIVATE respgate_warnings)
