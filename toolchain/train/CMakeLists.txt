# trajcast_train: windowing, baselines, CNN training under the three strategies, evaluation,
# reports, export and inspection; plus the import/train/eval/export/inspect subcommands.
add_library(trajcast_train STATIC
  windows.cc dataset.cc metrics.cc baselines.cc cnn_model.cc sha256.cc run.cc export.cc)
add_library(trajcast::train ALIAS trajcast_train)
target_include_directories(trajcast_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_train PUBLIC trajcast_nn trajcast_formats trajcast_fold trajcast_runtime Eigen3::Eigen
                      nlohmann_json::nlohmann_json PRIVATE trajcast_plot)
trajcast_set_warnings(trajcast_train)
trajcast_host_target(trajcast_train)
# GCC 12 reports a false -Wuninitialized inside its AVX-512 intrinsics when Eigen's dense solvers
# (baselines.cc) are inlined with -march=native.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(trajcast_train PRIVATE -Wno-uninitialized)
endif()

target_sources(trajcast PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/../cli/import.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/../cli/train.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/../cli/eval.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/../cli/export.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/../cli/inspect.cc)
target_link_libraries(trajcast PRIVATE trajcast_train)
