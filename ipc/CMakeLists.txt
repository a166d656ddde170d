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
# The idlc-generated C (types and descriptors) comes from respgate_wire (idl/), the library the
# installed package exports as respgate::wire: one copy of it in every program.
target_link_libraries(respgate_ipc PUBLIC CycloneDDS::ddsc respgate_wire PRIVATE respgate_warnings)
