# systemd/: install rules for the unit, udev rule and sysusers/tmpfiles snippets.
# Not built, only installed. Directories come from systemd's and udev's pkg-config
# files where present (Debian 12: /lib/systemd/system, /usr/lib/sysusers.d,
# /usr/lib/tmpfiles.d, /usr/lib/udev); override them with -D... for packaging.
# The units' ExecStart= are /usr/bin/respgated and /usr/bin/respgate-linac: install with CMAKE_INSTALL_PREFIX=/usr
# (the Debian package), or override ExecStart in a drop-in.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_get_variable(_rg_unitdir systemd systemdsystemunitdir)
  pkg_get_variable(_rg_sysusersdir systemd sysusersdir)
  pkg_get_variable(_rg_tmpfilesdir systemd tmpfilesdir)
  pkg_get_variable(_rg_udevdir udev udevdir)
endif()
if(NOT _rg_unitdir)
  set(_rg_unitdir /usr/lib/systemd/system)
endif()
if(NOT _rg_sysusersdir)
  set(_rg_sysusersdir /usr/lib/sysusers.d)
endif()
if(NOT _rg_tmpfilesdir)
  set(_rg_tmpfilesdir /usr/lib/tmpfiles.d)
endif()
if(NOT _rg_udevdir)
  set(_rg_udevdir /usr/lib/udev)
endif()
set(RESPGATE_SYSTEMD_UNITDIR "${_rg_unitdir}" CACHE PATH "Where respgated.service is installed")
set(RESPGATE_SYSUSERSDIR "${_rg_sysusersdir}" CACHE PATH "Where the sysusers.d snippet is installed")
set(RESPGATE_TMPFILESDIR "${_rg_tmpfilesdir}" CACHE PATH "Where the tmpfiles.d snippet is installed")
set(RESPGATE_UDEVRULESDIR "${_rg_udevdir}/rules.d" CACHE PATH "Where the udev rule is installed")

install(FILES respgated.service respgate-linac.service DESTINATION "${RESPGATE_SYSTEMD_UNITDIR}")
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
