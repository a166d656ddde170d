# systemd/: install rules for the units, udev rule and sysusers/tmpfiles snippets.
# Not built, only installed. Every directory is relative to the install prefix by default, so
# that `cmake --install BUILD --prefix P` puts everything under P (P/lib/systemd/system, ...):
# with CMAKE_INSTALL_PREFIX=/usr (the Debian package) they are /usr/lib/systemd/system,
# /usr/lib/sysusers.d, /usr/lib/tmpfiles.d and /usr/lib/udev/rules.d, where systemd and udev
# look (Debian 12 has a merged /usr). An absolute -D...=DIR overrides one for packaging.
# Not CMAKE_INSTALL_LIBDIR: Debian makes that lib/<multiarch>, where systemd does not look.
#
# Build trees configured before these defaults were relative have systemd's and udev's absolute
# pkg-config directories (or /usr/lib/...) cached: such a value is the old default, not a
# choice, and is reset once (RESPGATE_INSTALL_DIRS_RELATIVE marks a tree as done). Only in a
# tree configured before (CMAKE_CACHE_MAJOR_VERSION is cached after a first configure): on a
# fresh one every -D value is the user's.
if(DEFINED CACHE{CMAKE_CACHE_MAJOR_VERSION} AND NOT DEFINED CACHE{RESPGATE_INSTALL_DIRS_RELATIVE})
  set(_rg_old_defaults /usr/lib/systemd/system /usr/lib/sysusers.d /usr/lib/tmpfiles.d /usr/lib/udev/rules.d)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_get_variable(_rg_pc_unitdir systemd systemdsystemunitdir)
    pkg_get_variable(_rg_pc_sysusersdir systemd sysusersdir)
    pkg_get_variable(_rg_pc_tmpfilesdir systemd tmpfilesdir)
    pkg_get_variable(_rg_pc_udevdir udev udevdir)
    list(APPEND _rg_old_defaults "${_rg_pc_unitdir}" "${_rg_pc_sysusersdir}" "${_rg_pc_tmpfilesdir}"
      "${_rg_pc_udevdir}/rules.d")
  endif()
  foreach(_rg_var RESPGATE_SYSTEMD_UNITDIR RESPGATE_SYSUSERSDIR RESPGATE_TMPFILESDIR RESPGATE_UDEVRULESDIR)
    if(DEFINED CACHE{${_rg_var}} AND "$CACHE{${_rg_var}}" IN_LIST _rg_old_defaults)
      message(STATUS "systemd/: ${_rg_var} was the old absolute default $CACHE{${_rg_var}}: now under the prefix")
      unset(${_rg_var} CACHE)
    endif()
  endforeach()
endif()
set(RESPGATE_INSTALL_DIRS_RELATIVE ON CACHE INTERNAL "The systemd/udev install directories default to the prefix")
set(RESPGATE_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING
  "Where the .service units are installed (relative: under the install prefix)")
set(RESPGATE_SYSUSERSDIR "lib/sysusers.d" CACHE STRING
  "Where the sysusers.d snippet is installed (relative: under the install prefix)")
set(RESPGATE_TMPFILESDIR "lib/tmpfiles.d" CACHE STRING
  "Where the tmpfiles.d snippet is installed (relative: under the install prefix)")
set(RESPGATE_UDEVRULESDIR "lib/udev/rules.d" CACHE STRING
  "Where the udev rule is installed (relative: under the install prefix)")

# The units in the source say ExecStart=/usr/bin/... (what the package installs, and what
# tests/systemd verifies). At install time, when the prefix is known (cmake --install --prefix
# may change it after configuring), each ExecStart is pointed at the installed binary instead:
# <prefix>/<bindir>, or an absolute CMAKE_INSTALL_BINDIR as it is.
set(_rg_units respgated.service respgate-linac.service)
set(_rg_unit_staging "${CMAKE_CURRENT_BINARY_DIR}/installed-units")
install(CODE "set(_rg_unit_source \"${CMAKE_CURRENT_SOURCE_DIR}\")
set(_rg_unit_staging \"${_rg_unit_staging}\")
set(_rg_unit_bindir \"${CMAKE_INSTALL_BINDIR}\")
set(_rg_units \"${_rg_units}\")")
install(CODE [[
if(NOT IS_ABSOLUTE "${_rg_unit_bindir}")
  set(_rg_unit_bindir "${CMAKE_INSTALL_PREFIX}/${_rg_unit_bindir}")
endif()
# systemd splits ExecStart= at white space: a path with any cannot be written unquoted.
if(_rg_unit_bindir MATCHES "[ \t\n]")
  message(FATAL_ERROR "respgate: the units cannot name a binary in \"${_rg_unit_bindir}\" (white space)")
endif()
foreach(_rg_unit IN LISTS _rg_units)
  file(READ "${_rg_unit_source}/${_rg_unit}" _rg_text)
  string(REPLACE "\nExecStart=/usr/bin/" "\nExecStart=${_rg_unit_bindir}/" _rg_text "${_rg_text}")
  file(WRITE "${_rg_unit_staging}/${_rg_unit}" "${_rg_text}")
endforeach()
]])
list(TRANSFORM _rg_units PREPEND "${_rg_unit_staging}/" OUTPUT_VARIABLE _rg_staged_units)
install(FILES ${_rg_staged_units} DESTINATION "${RESPGATE_SYSTEMD_UNITDIR}")
install(FILES respgate.sysusers DESTINATION "${RESPGATE_SYSUSERSDIR}" RENAME respgate.conf)
install(FILES respgate.tmpfiles DESTINATION "${RESPGATE_TMPFILESDIR}" RENAME respgate.conf)
# The camera the udev rule opens to the service: -DRESPGATE_CAMERA_USB_ID=vvvv:pppp (from
# `lsusb` or `respgatectl devices`). Empty: the rule installed keeps its placeholders and
# matches nothing until the site sets the ids (the rule's header says how).
set(RESPGATE_CAMERA_USB_ID "" CACHE STRING "The camera's USB id vvvv:pppp for the udev rule (empty: placeholders)")
if(RESPGATE_CAMERA_USB_ID)
  include(${CMAKE_SOURCE_DIR}/cmake/respgate_camera_rule.cmake)
  respgate_camera_rule(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/60-respgate-camera.rules
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/60-respgate-camera.rules USB_ID "${RESPGATE_CAMERA_USB_ID}")
  set(RESPGATE_CAMERA_RULE ${CMAKE_CURRENT_BINARY_DIR}/60-respgate-camera.rules)
else()
  set(RESPGATE_CAMERA_RULE ${CMAKE_CURRENT_SOURCE_DIR}/60-respgate-camera.rules)
endif()
install(FILES "${RESPGATE_CAMERA_RULE}" DESTINATION "${RESPGATE_UDEVRULESDIR}")
# tests/install compares the installed rule with this one.
set(RESPGATE_CAMERA_RULE "${RESPGATE_CAMERA_RULE}" PARENT_SCOPE)
