# Bootstrap: trajectories from raw video (detectors through cv::dnn, MIL tracking, KL failure test,
# contact sheets, scoring against synthetic truth, merging shards). OpenCV is PRIVATE: command.h,
# options.h and merge.h, what the CLI includes, are OpenCV-free; tests and benchmarks that reach
# inside link OpenCV themselves.
add_library(trajcast_bootstrap STATIC
  bootstrap.cc command.cc contact_sheet.cc detector.cc failure_checks.cc failure_test.cc frame_source.cc scoring.cc
  merge.cc window_loop.cc)
target_include_directories(trajcast_bootstrap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_bootstrap
  PUBLIC trajcast_formats nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_dnn opencv_video Threads::Threads)
trajcast_set_warnings(trajcast_bootstrap)
trajcast_host_target(trajcast_bootstrap)
