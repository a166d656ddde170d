# man/: the tools' manual pages, made at build time by help2man from each tool's --help, with
# the sections --help does not have (EXIT STATUS, ENVIRONMENT, FILES, SEE ALSO) from the
# include files here. Installed in <datadir>/man/manN.
#
# --version-string gives help2man the version, so it never runs the tool's --version (which a
# tool may not have). The tools run with the loopback DDS configuration, should --help ever
# start DDS.
option(RESPGATE_MAN_PAGES "Make and install the manual pages (needs help2man)" ON)
if(NOT RESPGATE_MAN_PAGES)
  return()
endif()
find_program(RESPGATE_HELP2MAN help2man)
find_program(RESPGATE_GZIP gzip)
if(NOT RESPGATE_HELP2MAN OR NOT RESPGATE_GZIP)
  message(FATAL_ERROR "man/: help2man or gzip not found (Debian packages help2man and gzip, "
                      "scripts/install-deps.sh); or configure with -DRESPGATE_MAN_PAGES=OFF")
endif()

# respgate_man_page(TOOL SECTION "NAME line")
function(respgate_man_page tool section name)
  set(roff "${CMAKE_CURRENT_BINARY_DIR}/${tool}.${section}")
  set(page "${roff}.gz")
  set(includes "${CMAKE_CURRENT_SOURCE_DIR}/${tool}.h2m" "${CMAKE_CURRENT_SOURCE_DIR}/environment.h2m")
  add_custom_command(OUTPUT "${page}"
    COMMAND "${CMAKE_COMMAND}" -E env "CYCLONEDDS_URI=file://${CMAKE_SOURCE_DIR}/config/cyclonedds-loopback.xml"
      "${RESPGATE_HELP2MAN}" --no-info --section=${section} --name=${name}
        --version-string=${PROJECT_VERSION} --source=respgate
        --include=${CMAKE_CURRENT_SOURCE_DIR}/${tool}.h2m
        --include=${CMAKE_CURRENT_SOURCE_DIR}/environment.h2m
        --output=${roff} "$<TARGET_FILE:${tool}>"
    COMMAND "${RESPGATE_GZIP}" -9 -n -f "${roff}"
    DEPENDS ${tool} ${includes}
    COMMENT "help2man: ${tool}(${section})"
    VERBATIM)
  set_property(GLOBAL APPEND PROPERTY RESPGATE_MAN_PAGES "${page}")
  install(FILES "${page}" DESTINATION "${CMAKE_INSTALL_MANDIR}/man${section}")
endfunction()

respgate_man_page(respgated 8 "respiratory gating daemon: ToF camera to per-frame beam permit decisions")
respgate_man_page(respgatectl 1 "respgate's operator tool: status, commands, monitor, replay, devices")
respgate_man_page(respgate-linac 8 "the LINAC's beam permit from one room's respgated decisions")
respgate_man_page(respgate-calibrate 1 "respgate's distance and optical camera calibration")
get_property(_rg_pages GLOBAL PROPERTY RESPGATE_MAN_PAGES)
add_custom_target(respgate_man_pages ALL DEPENDS ${_rg_pages})
