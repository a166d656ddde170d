# The futex wake-up of a consumer thread (drivers/wakeup.hpp): a frame source wakes its reader
# with it, and the daemons' loops wake each other; a library of its own so that a program that
# needs only it (respgate-linac) links no frame source.
add_library(respgate_wakeup STATIC wakeup.cpp)
target_link_libraries(respgate_wakeup PRIVATE respgate_warnings)

# drivers/: frame sources behind drivers/frame_source.hpp, and calibration files on disk.
add_library(respgate_drivers STATIC
  sim/sim_phantom.cpp
  sim/phantom_body.cpp
  sim/breathing_model.cpp
  sim/sim_random.cpp
  sim/sim_calibration.cpp
  sim/sim_checkerboard.cpp
  sim/breathing_waveform.cpp
  sim/synthetic_breathing.cpp
  sim/breath_hold_session.cpp
  sim/breathing_trace_file.cpp
  calibration/calibration_file.cpp
  calibration/intrinsics_file.cpp
  calibration/board_captures.cpp
)
# The camera intrinsics file (calibration/intrinsics_file.cpp) writes and reads the camera in the
# session format's JSON form (core/recording/camera_json.hpp).
target_link_libraries(respgate_drivers PUBLIC respgate_core Threads::Threads
  PRIVATE respgate_recording respgate_warnings)

# drivers/replay/: a recorded session (.rgrec) as a frame source.
add_library(respgate_replay STATIC
  replay/file_byte_source.cpp
  replay/replay_source.cpp
  replay/session_boards.cpp
)
# respgate_drivers: the board captures a calibration takes (replay/session_boards.cpp).
target_link_libraries(respgate_replay PUBLIC respgate_recording respgate_core respgate_drivers PRIVATE respgate_warnings)

# drivers/usb/: USB Video Class cameras, the layers that need no USB bus (payload headers,
# frame assembly, device clock mapping); the libusb transport comes on top of them.
add_library(respgate_usb STATIC
  usb/uvc_payload.cpp
  usb/uvc_frame_assembler.cpp
  usb/uvc_clock.cpp
  usb/uvc_descriptors.cpp
  usb/uvc_pixel_formats.cpp
  usb/uvc_transport.cpp
  usb/uvc_probe_commit.cpp
)
target_link_libraries(respgate_usb PRIVATE respgate_warnings)

# drivers/usb/: a UVC camera as a FrameSource over any UvcTransport (the frames into core's
# Frame, raw correlation samples through core's ToF decode, the reader woken by a Wakeup).
add_library(respgate_uvc_source STATIC usb/uvc_frame_source.cpp)
target_link_libraries(respgate_uvc_source PUBLIC respgate_usb respgate_tof respgate_wakeup PRIVATE respgate_warnings)

# drivers/usb/ at the libusb edge: the context, device enumeration, the configuration
# descriptor written back into bytes for the parser, the UVC transport (transfers, hot-plug).
add_library(respgate_usb_libusb STATIC
  usb/usb_context.cpp
  usb/usb_configuration_bytes.cpp
  usb/libusb_uvc_transport.cpp
)
target_link_libraries(respgate_usb_libusb PUBLIC respgate_usb PkgConfig::LIBUSB Threads::Threads PRIVATE respgate_warnings)
