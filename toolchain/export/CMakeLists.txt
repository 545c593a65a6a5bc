# The exporter's exact folding: plain C++ on formats::ModelSpec (no Eigen, no OpenCV), so host
# tools and benchmarks can fold a model without the training stack.
add_library(trajcast_fold STATIC fold.cc fold_linear.cc)
add_library(trajcast::fold ALIAS trajcast_fold)
target_include_directories(trajcast_fold PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_fold PUBLIC trajcast_formats)
trajcast_set_warnings(trajcast_fold)

if(NOT TRAJCAST_BUILD_TOOLCHAIN)
  return()
endif()
# Export: a trained checkpoint -> the model file (.tcm), checked by a runtime round trip against
# the Eigen forward pass; `inspect` prints and verifies a file.
add_library(trajcast_export STATIC export.cc)
target_include_directories(trajcast_export PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_export PUBLIC trajcast_train trajcast_fold trajcast_formats trajcast_runtime PRIVATE trajcast_host)
trajcast_set_warnings(trajcast_export)
trajcast_host_target(trajcast_export)
