# trajcast_synth: the synthetic dashcam scene (OpenCV for drawing and video output).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(nlohmann_json 3 REQUIRED)

add_library(trajcast_synth STATIC plan.cc geometry.cc render.cc scene.cc)
add_library(trajcast::synth ALIAS trajcast_synth)
target_include_directories(trajcast_synth PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(trajcast_synth PUBLIC trajcast_formats opencv_core PRIVATE opencv_imgproc opencv_imgcodecs
                      opencv_videoio nlohmann_json::nlohmann_json)
trajcast_set_warnings(trajcast_synth)
trajcast_host_target(trajcast_synth)

if(TARGET trajcast)
  target_sources(trajcast PRIVATE ${PROJECT_SOURCE_DIR}/toolchain/cli/synth.cc)
  target_link_libraries(trajcast PRIVATE trajcast_synth)
endif()
