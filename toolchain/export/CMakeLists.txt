# Export: a trained checkpoint -> the model file (.tcm), checked by a runtime round trip against
# the Eigen forward pass; `inspect` prints and verifies a file.
add_library(trajcast_export STATIC export.cc)
target_include_directories(trajcast_export PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_export PUBLIC trajcast_train trajcast_formats trajcast_runtime PRIVATE trajcast_host)
trajcast_set_warnings(trajcast_export)
trajcast_host_target(trajcast_export)
