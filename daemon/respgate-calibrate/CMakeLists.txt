# respgate-calibrate: builds the distance calibration file, and (optical) the camera intrinsics
# file. OpenCV's calib3d is linked here only: never by the daemon or core/.
#
# Debian's OpenCVConfig.cmake comes only with libopencv-dev, which pulls in every module
# (dnn, viz, contrib, ...). The split packages this tool needs (libopencv-core-dev,
# -imgproc-dev, -calib3d-dev) ship headers and libraries without it: use the config when it
# is there, otherwise find the three modules directly.
find_package(OpenCV 4 QUIET CONFIG COMPONENTS core imgproc calib3d)
if(OpenCV_FOUND)
  set(RESPGATE_OPENCV_INCLUDE_DIRS ${OpenCV_INCLUDE_DIRS})
  set(RESPGATE_OPENCV_LIBS opencv_core opencv_imgproc opencv_calib3d)
else()
  find_path(RESPGATE_OPENCV_INCLUDE_DIRS opencv2/calib3d.hpp PATH_SUFFIXES opencv4 REQUIRED)
  set(RESPGATE_OPENCV_LIBS)
  foreach(module core imgproc calib3d)
    find_library(RESPGATE_OPENCV_${module} opencv_${module} REQUIRED)
    list(APPEND RESPGATE_OPENCV_LIBS ${RESPGATE_OPENCV_${module}})
  endforeach()
endif()

add_executable(respgate-calibrate
  main.cpp
  optical_calibration.cpp
  optical_command.cpp
  session_views.cpp
)
target_include_directories(respgate-calibrate SYSTEM PRIVATE ${RESPGATE_OPENCV_INCLUDE_DIRS})
target_link_libraries(respgate-calibrate PRIVATE respgate_drivers respgate_replay respgate_core respgate_tool_common
  ${RESPGATE_OPENCV_LIBS} respgate_warnings)
install(TARGETS respgate-calibrate RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
