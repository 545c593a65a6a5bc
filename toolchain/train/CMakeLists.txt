# trajcast_train: windowing, baselines, CNN training under the three strategies, evaluation,
# reports (the `train` and `eval` subcommands in cli/).
add_library(trajcast_train STATIC
  windows.cc dataset.cc metrics.cc methods.cc baselines.cc regressors.cc cnn_model.cc cnn_train.cc checkpoint.cc
  settings.cc tables.cc plots.cc run.cc fit.cc eval.cc crossval.cc crossval_summary.cc stats.cc)
add_library(trajcast::train ALIAS trajcast_train)
target_include_directories(trajcast_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_train PUBLIC trajcast_nn trajcast_formats trajcast_runtime Eigen3::Eigen
                      nlohmann_json::nlohmann_json trajcast_host)
trajcast_set_warnings(trajcast_train)
trajcast_host_target(trajcast_train)
# GCC 12 reports a false -Wuninitialized inside its AVX-512 intrinsics when Eigen's dense solvers
# (baselines.cc) are inlined with -march=native.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(trajcast_train PRIVATE -Wno-uninitialized)
endif()

