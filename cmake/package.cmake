# The CMake package of an installed respgate: <libdir>/cmake/respgate/ holds respgateConfig.cmake,
# its version file and the exported respgate::wire (idl/CMakeLists.txt). Every path in them is
# relative to the config file, so the package works under any prefix (and from a DESTDIR copy).
include(CMakePackageConfigHelpers)
set(RESPGATE_CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/respgate")
install(EXPORT respgateTargets NAMESPACE respgate:: FILE respgateTargets.cmake
  DESTINATION "${RESPGATE_CMAKE_DESTINATION}")
configure_package_config_file("${CMAKE_CURRENT_LIST_DIR}/respgateConfig.cmake.in"
  "${CMAKE_BINARY_DIR}/respgateConfig.cmake"
  INSTALL_DESTINATION "${RESPGATE_CMAKE_DESTINATION}"
  PATH_VARS RESPGATE_IDL_DESTINATION)
# The wire contract only ever appends within a major version (respgate.idl's compatibility
# rule): a client built for x.y works with any later x.*.
write_basic_package_version_file("${CMAKE_BINARY_DIR}/respgateConfigVersion.cmake"
  COMPATIBILITY SameMajorVersion)
install(FILES "${CMAKE_BINARY_DIR}/respgateConfig.cmake" "${CMAKE_BINARY_DIR}/respgateConfigVersion.cmake"
  DESTINATION "${RESPGATE_CMAKE_DESTINATION}")
