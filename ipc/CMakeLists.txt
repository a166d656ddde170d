# ipc/: Cyclone DDS C API in small RAII types; QoS in one place (qos.cpp).
# Headers: dds_error, entity, partition, participant, security, topics (traits, bounded strings), topic, qos,
# writer, reader. Writer<T> and Reader<T> are header-only templates.
add_library(respgate_ipc STATIC
  dds_error.cpp
  participant.cpp
  partition.cpp
  security.cpp
  qos.cpp
)
# The idlc-generated C (type descriptors) is compiled into this library only: respgate_idl
# is linked PRIVATE (its INTERFACE sources would otherwise be compiled again into every
# consumer), and only its include directory is passed on for "respgate.h".
target_link_libraries(respgate_ipc PUBLIC CycloneDDS::ddsc PRIVATE respgate_idl respgate_warnings)
target_include_directories(respgate_ipc PUBLIC
  $<TARGET_PROPERTY:respgate_idl,INTERFACE_INCLUDE_DIRECTORIES>)
