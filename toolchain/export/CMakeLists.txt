# The exporter's exact folding: plain C++ on formats::ModelSpec (no Eigen, no OpenCV), so host
# tools and benchmarks can fold a model without the training stack.
add_library(trajcast_fold STATIC fold.cc)
add_library(trajcast::fold ALIAS trajcast_fold)
target_include_directories(trajcast_fold PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_fold PUBLIC trajcast_formats)
trajcast_set_warnings(trajcast_fold)
