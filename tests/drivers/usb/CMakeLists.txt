# tests/drivers/usb: the UVC layers without hardware.
respgate_add_test(test_uvc_payload SOURCES test_uvc_payload.cpp LIBS respgate_usb)
respgate_add_test(test_uvc_frame_assembler SOURCES test_uvc_frame_assembler.cpp LIBS respgate_usb)
respgate_add_test(test_uvc_clock SOURCES test_uvc_clock.cpp LIBS respgate_usb)

# The descriptor parser, on descriptors built field by field and on real cameras' `lsusb -v`
# dumps (descriptors/, rebuilt into bytes by lsusb_descriptor_text.cpp).
add_library(respgate_lsusb_text STATIC lsusb_descriptor_text.cpp)
target_link_libraries(respgate_lsusb_text PRIVATE respgate_warnings)
respgate_add_test(test_uvc_descriptors SOURCES test_uvc_descriptors.cpp LIBS respgate_usb respgate_lsusb_text)
respgate_add_test(test_uvc_descriptors_cameras SOURCES test_uvc_descriptors_cameras.cpp LIBS respgate_usb respgate_lsusb_text)

# Probe/commit negotiation and the alternate setting, on the cameras' dumps and a fake control pipe.
respgate_add_test(test_uvc_probe_commit SOURCES test_uvc_probe_commit.cpp LIBS respgate_usb respgate_lsusb_text)

# The libusb edge: the tree-to-bytes rewrite, and enumeration on whatever machine runs the tests
# (on one without a USB bus, the listing must say so).
respgate_add_test(test_usb_configuration_bytes SOURCES test_usb_configuration_bytes.cpp LIBS respgate_usb_libusb)
respgate_add_test(test_usb_context SOURCES test_usb_context.cpp LIBS respgate_usb_libusb LABELS any-machine TIMEOUT 30)

# The frame source on a fake transport that plays scripted payload streams on its own thread.
respgate_add_test(test_uvc_frame_source SOURCES test_uvc_frame_source.cpp LIBS respgate_uvc_source TIMEOUT 60)

# The libusb transport on this machine: with no bus or no such camera, open() says so plainly.
respgate_add_test(test_libusb_uvc_transport SOURCES test_libusb_uvc_transport.cpp LIBS respgate_usb_libusb LABELS any-machine TIMEOUT 30)
