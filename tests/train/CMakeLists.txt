# Training, baselines, metrics, reports, export round trip and the CLI's flag handling.
# The scikit-learn cross-checks skip with a message when /usr/bin/python3 has no sklearn.
trajcast_add_test_suite(train_tests
  SOURCES data_test.cc baselines_test.cc methods_test.cc run_test.cc cli_test.cc quality_test.cc box_inputs_test.cc
          protocol_test.cc cnn_options_test.cc
  LIBS trajcast_train trajcast_export trajcast_formats trajcast_runtime
  LABELS train)
target_compile_definitions(train_tests PRIVATE TRAJCAST_CLI_PATH="$<TARGET_FILE:trajcast>")
add_dependencies(train_tests trajcast)
# GCC 12's false -Wuninitialized inside its AVX-512 intrinsics when Eigen's double GEMM is inlined
# with -march=native (as for trajcast_train, toolchain/train/CMakeLists.txt).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(protocol_test.cc PROPERTIES COMPILE_OPTIONS -Wno-uninitialized)
endif()
