# tests/install: `cmake --install` of this build into a temporary root, and the tree it leaves
# (check_install.sh says what is checked). A plain CTest test: the check is a shell script.
# The installed tools are the built ones, so the test needs a full build (as ctest does).
find_program(RESPGATE_BASH bash)
if(NOT RESPGATE_BASH)
  message(STATUS "tests/install: bash not found, install_tree not registered")
  return()
endif()
add_test(NAME install_tree
  COMMAND "${RESPGATE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh"
    --cmake "${CMAKE_COMMAND}"
    --build "${CMAKE_BINARY_DIR}"
    --source "${CMAKE_SOURCE_DIR}"
    --camera-rule "${RESPGATE_CAMERA_RULE}"
    --bindir "${CMAKE_INSTALL_BINDIR}"
    --datadir "${CMAKE_INSTALL_DATADIR}"
    --sysconfdir "${CMAKE_INSTALL_SYSCONFDIR}"
    --unitdir "${RESPGATE_SYSTEMD_UNITDIR}"
    --sysusersdir "${RESPGATE_SYSUSERSDIR}"
    --tmpfilesdir "${RESPGATE_TMPFILESDIR}"
    --udevrulesdir "${RESPGATE_UDEVRULESDIR}"
    --libdir "${CMAKE_INSTALL_LIBDIR}"
    --includedir "${CMAKE_INSTALL_INCLUDEDIR}"
    --mandir "${CMAKE_INSTALL_MANDIR}"
    --build-type "${CMAKE_BUILD_TYPE}")
# Every install of this build stages its units in the build tree (systemd/CMakeLists.txt) with
# its own prefix's ExecStart: the install tests take turns (RESOURCE_LOCK).
set_tests_properties(install_tree PROPERTIES
  TIMEOUT 60
  LABELS "install"
  RESOURCE_LOCK respgate_install_staging)

# The .deb (cpack -G DEB): its files, control fields and maintainer scripts (check_deb.sh).
find_program(RESPGATE_DPKG_DEB dpkg-deb)
if(RESPGATE_DPKG_DEB)
  add_test(NAME install_deb
    COMMAND "${RESPGATE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/check_deb.sh"
      --cpack "${CMAKE_CPACK_COMMAND}" --cmake "${CMAKE_COMMAND}"
      --build "${CMAKE_BINARY_DIR}" --source "${CMAKE_SOURCE_DIR}" --libdir "${CMAKE_INSTALL_LIBDIR}")
  set_tests_properties(install_deb PROPERTIES TIMEOUT 300 LABELS "install" RESOURCE_LOCK respgate_install_staging)
else()
  message(STATUS "tests/install: dpkg-deb not found, install_deb not registered")
endif()

# examples/linac-client built against the installed package and run against respgated
# (check_linac_client.sh); exit 77 (skipped) when not root.
add_test(NAME install_linac_client
  COMMAND "${RESPGATE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/check_linac_client.sh"
    --cmake "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}" --source "${CMAKE_SOURCE_DIR}"
    --bindir "${CMAKE_INSTALL_BINDIR}")
set_tests_properties(install_linac_client PROPERTIES TIMEOUT 120 LABELS "install" SKIP_RETURN_CODE 77
  RESOURCE_LOCK respgate_install_staging)

# Builds outside the presets: a plain configure leaves warnings as warnings, every preset makes
# them errors, and a stage that GCC 12 once warned about at -O3 builds at Release with -Werror.
add_test(NAME build_types
  COMMAND "${RESPGATE_BASH}" "${CMAKE_CURRENT_SOURCE_DIR}/check_build_types.sh"
    --source "${CMAKE_SOURCE_DIR}" --cmake "${CMAKE_COMMAND}")
set_tests_properties(build_types PROPERTIES TIMEOUT 600 LABELS "install")
