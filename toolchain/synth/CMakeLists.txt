# trajcast_synth: the synthetic dashcam scene (OpenCV for drawing and video output, PRIVATE:
# synth.h only declares cv::Mat).
add_library(trajcast_synth STATIC plan.cc geometry.cc render.cc render_vehicle.cc scene.cc)
add_library(trajcast::synth ALIAS trajcast_synth)
target_include_directories(trajcast_synth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_synth PUBLIC trajcast_formats PRIVATE opencv_core opencv_imgproc opencv_imgcodecs
                      opencv_videoio nlohmann_json::nlohmann_json)
trajcast_set_warnings(trajcast_synth)
trajcast_host_target(trajcast_synth)

