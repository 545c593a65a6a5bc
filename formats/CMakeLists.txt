# Host-side file formats shared by the toolchain, the simulator and the tests: tracks CSV, KITTI
# labels, model file builder/reader, atomic writes. Standard library + FlatBuffers only (no OpenCV, no Eigen).
add_library(trajcast_formats STATIC atomic_file.cc tracks_csv.cc model_file.cc kitti_labels.cc)
add_library(trajcast::formats ALIAS trajcast_formats)
target_include_directories(trajcast_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_formats PUBLIC trajcast_runtime PRIVATE trajcast_runtime_planning trajcast_schema)
trajcast_set_warnings(trajcast_formats)
