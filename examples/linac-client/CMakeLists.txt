# A LINAC client of respgate's wire contract, built against an installed respgate:
#   cmake -S examples/linac-client -B build-client -DCMAKE_PREFIX_PATH=/usr (or the prefix)
#   cmake --build build-client
# Only find_package(respgate) and Cyclone DDS's C API: nothing of respgate's own sources.
cmake_minimum_required(VERSION 3.25)
project(respgate_linac_client VERSION 1.0 LANGUAGES C)

find_package(respgate 0.1 REQUIRED)

add_executable(respgate-linac-client main.c client_qos.c options.c permit.c)
set_target_properties(respgate-linac-client PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_link_libraries(respgate-linac-client PRIVATE respgate::wire m)
