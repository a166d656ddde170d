# config/: the site configuration templates, installed into <sysconfdir>/respgate/ as the names
# the systemd units read (respgated.toml, cyclonedds.xml). CMAKE_INSTALL_SYSCONFDIR is "etc"
# under the prefix by default, and /etc under the prefix /usr (the Debian package, cmake/debian.cmake).
#
# A site edits these files in place, so a reinstall or upgrade must never replace an edited one:
# when the installed file differs from the template, the template is installed beside it as
# NAME.new (as dpkg and rpm do with conffiles) and the install says so. cyclonedds-loopback.xml
# is for the tests and the demo only and is not installed.
set(RESPGATE_CONFIG_DESTINATION "${CMAKE_INSTALL_SYSCONFDIR}/respgate")
install(CODE "set(_rg_config_source \"${CMAKE_CURRENT_SOURCE_DIR}\")
set(_rg_config_destination \"${RESPGATE_CONFIG_DESTINATION}\")")
install(CODE [[
if(IS_ABSOLUTE "${_rg_config_destination}")
  set(_rg_config_dir "${_rg_config_destination}")
elseif(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  # As GNUInstallDirs has it: the prefix /usr keeps its configuration in /etc (the package).
  set(_rg_config_dir "/${_rg_config_destination}")
else()
  set(_rg_config_dir "${CMAKE_INSTALL_PREFIX}/${_rg_config_destination}")
endif()
foreach(_rg_pair "site-respgated.toml=respgated.toml" "site-cyclonedds.xml=cyclonedds.xml")
  string(REPLACE "=" ";" _rg_pair "${_rg_pair}")
  list(GET _rg_pair 0 _rg_template)
  list(GET _rg_pair 1 _rg_name)
  set(_rg_installed "$ENV{DESTDIR}${_rg_config_dir}/${_rg_name}")
  set(_rg_as "${_rg_name}")
  if(EXISTS "${_rg_installed}")
    file(SHA256 "${_rg_installed}" _rg_have)
    file(SHA256 "${_rg_config_source}/${_rg_template}" _rg_new)
    if(NOT _rg_have STREQUAL _rg_new)
      set(_rg_as "${_rg_name}.new")
      message(STATUS "Kept the edited ${_rg_installed}; the new template is ${_rg_as}")
    endif()
  endif()
  file(INSTALL DESTINATION "${_rg_config_dir}" TYPE FILE RENAME "${_rg_as}"
    FILES "${_rg_config_source}/${_rg_template}")
endforeach()
]])
