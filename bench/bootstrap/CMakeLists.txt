# bench_bootstrap: end-to-end bootstrap fps vs real time and vs the one-thread full-resolution pipeline.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc videoio video)  # imported targets are per directory
add_executable(bench_bootstrap bench_bootstrap.cc)
target_include_directories(bench_bootstrap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_bootstrap PRIVATE trajcast_bootstrap opencv_core opencv_imgproc opencv_videoio opencv_video)
target_compile_definitions(bench_bootstrap PRIVATE TRAJCAST_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
trajcast_set_warnings(bench_bootstrap)
trajcast_host_target(bench_bootstrap)
