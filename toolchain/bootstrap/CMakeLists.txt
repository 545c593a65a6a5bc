# Bootstrap: trajectories from raw video (detectors through cv::dnn, MIL tracking, KL failure test,
# review sheets, scoring against synthetic truth). The only part of the toolchain that uses OpenCV.
add_library(trajcast_bootstrap STATIC
  bootstrap.cc detector.cc failure_test.cc frame_source.cc review.cc scoring.cc)
target_include_directories(trajcast_bootstrap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_bootstrap
  PUBLIC opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_dnn opencv_video
         nlohmann_json::nlohmann_json trajcast_formats
  PRIVATE Threads::Threads)
trajcast_set_warnings(trajcast_bootstrap)
trajcast_host_target(trajcast_bootstrap)

target_sources(trajcast PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../cli/bootstrap.cc)
target_link_libraries(trajcast PRIVATE trajcast_bootstrap)
