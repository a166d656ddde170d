# tests/drivers/usb: the UVC layers without hardware.
respgate_add_test(test_uvc_payload SOURCES test_uvc_payload.cpp LIBS respgate_usb)
respgate_add_test(test_uvc_frame_assembler SOURCES test_uvc_frame_assembler.cpp LIBS respgate_usb)
respgate_add_test(test_uvc_clock SOURCES test_uvc_clock.cpp LIBS respgate_usb)
