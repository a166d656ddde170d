# respgate_camera_rule(SOURCE rule OUTPUT path USB_ID vvvv:pppp)
# Writes the udev rule SOURCE to OUTPUT with its placeholder ids (XXXX/YYYY) replaced by the
# camera's USB id: vendor and product as `lsusb` and `respgatectl devices` print them, 4
# lowercase hex digits each (sysfs compares the strings, so 8086 matches and 0x8086 never does).
function(respgate_camera_rule)
  cmake_parse_arguments(R "" "SOURCE;OUTPUT;USB_ID" "" ${ARGN})
  if(NOT R_USB_ID MATCHES "^([0-9a-f][0-9a-f][0-9a-f][0-9a-f]):([0-9a-f][0-9a-f][0-9a-f][0-9a-f])$")
    message(FATAL_ERROR "camera USB id must be vvvv:pppp, 4 lowercase hex digits each as lsusb prints them, "
                        "not '${R_USB_ID}'")
  endif()
  set(vendor "${CMAKE_MATCH_1}")
  set(product "${CMAKE_MATCH_2}")
  file(READ "${R_SOURCE}" rule)
  string(REPLACE "ATTR{idVendor}==\"XXXX\"" "ATTR{idVendor}==\"${vendor}\"" rule "${rule}")
  string(REPLACE "ATTR{idProduct}==\"YYYY\"" "ATTR{idProduct}==\"${product}\"" rule "${rule}")
  file(WRITE "${R_OUTPUT}" "${rule}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${R_SOURCE}")
endfunction()
