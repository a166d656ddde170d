# tests/security: DDS Security on loopback with a fresh PKI per run (scripts/site-pki.sh).
# respgate-sec-probe performs one DDS action under the identity of CYCLONEDDS_URI.
add_executable(respgate-sec-probe sec_probe.cpp)
target_link_libraries(respgate-sec-probe PRIVATE respgate_ipc CLI11::CLI11 respgate_warnings)

respgate_add_test(test_security_dds SOURCES test_security_dds.cpp TIMEOUT 420 LABELS integration security)
add_dependencies(test_security_dds respgated respgatectl respgate-linac respgate-sec-probe)

respgate_add_test(test_security_policy SOURCES test_security_policy.cpp TIMEOUT 90 LABELS integration security)
add_dependencies(test_security_policy respgated respgate-linac)

foreach(t test_security_dds test_security_policy)
  target_compile_definitions(${t} PRIVATE RESPGATE_TEST_LOOPBACK_URI="${RESPGATE_LOOPBACK_URI}")
endforeach()

# The PKI script itself: files, signatures, subjects, grants, idempotence (openssl only).
add_test(NAME test_site_pki COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_site_pki.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(test_site_pki PROPERTIES TIMEOUT 180 LABELS security)
