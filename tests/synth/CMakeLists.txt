# trajcast_synth is added by toolchain/CMakeLists.txt; without the toolchain there is nothing to test.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)  # imported targets are per directory
if(TARGET trajcast_synth)
  trajcast_add_test_suite(synth_tests SOURCES synth_test.cc
                          LIBS trajcast_synth trajcast_formats opencv_core opencv_imgproc opencv_videoio opencv_imgcodecs
                          LABELS synth)
endif()
