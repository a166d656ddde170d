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
    --udevrulesdir "${RESPGATE_UDEVRULESDIR}")
set_tests_properties(install_tree PROPERTIES
  TIMEOUT 60
  LABELS "install")
