# The bootstrap reaches inside the stage (detector decoding, the failure test on cv::Mat), so it
# links OpenCV itself: the stage keeps OpenCV PRIVATE.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio video dnn)  # imported targets are per directory
trajcast_add_test_suite(bootstrap_tests
  SOURCES detector_test.cc failure_checks_test.cc failure_test_test.cc pipeline_test.cc shard_test.cc
  LIBS trajcast_bootstrap opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_dnn opencv_video
  LABELS bootstrap)
# shard_test.cc runs the CLI (synth, bootstrap --frames, merge).
target_compile_definitions(bootstrap_tests PRIVATE TRAJCAST_CLI_PATH="$<TARGET_FILE:trajcast>")
add_dependencies(bootstrap_tests trajcast)
