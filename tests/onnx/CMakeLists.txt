# ONNX in and out (toolchain/onnx, docs/ONNX.md). make_models.py writes every ONNX model the cases
# read once per ctest run (fixture onnx_models: the issue's matrix of PyTorch 1.13 exports with
# PyTorch's float64 forecasts, and the bad inputs); without torch or python3-onnx it writes
# models/SKIPPED and the cases that need them report skipped. ort_test.cc runs WriteOnnx's and
# export's files in ONNX Runtime through ort_run.js (node, tests/onnx/node_modules/onnxruntime-node,
# installed by scripts/deps --browser); without them its cases report skipped (needs onnxruntime).
set(onnx_models ${CMAKE_CURRENT_BINARY_DIR}/models)
if(EXISTS /usr/bin/python3)  # Debian's, which has python3-torch and python3-onnx (not a pyenv shim's)
  add_test(NAME onnx.make_models COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_models.py ${onnx_models})
else()  # no models: the cases report skipped (needs torch), which scripts/check-skips confirms
  add_test(NAME onnx.make_models COMMAND ${CMAKE_COMMAND} -E rm -rf ${onnx_models})
endif()
set_tests_properties(onnx.make_models PROPERTIES FIXTURES_SETUP onnx_models LABELS onnx TIMEOUT 300)
trajcast_add_test_suite(onnx_tests
  SOURCES matrix_test.cc import_test.cc roundtrip_test.cc ort_test.cc
  LIBS trajcast_onnx trajcast_train trajcast_export trajcast_formats trajcast_runtime
  LABELS onnx
  FIXTURES onnx_models)
target_compile_definitions(onnx_tests PRIVATE TRAJCAST_CLI_PATH="$<TARGET_FILE:trajcast>"
                           TRAJCAST_ONNX_MODELS="${onnx_models}"
                           TRAJCAST_ONNX_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")  # ort_run.js, node_modules
add_dependencies(onnx_tests trajcast)
if(TARGET firmware_sim)  # the worked example ends in firmware_sim (examples/pytorch/README.md)
  target_sources(onnx_tests PRIVATE example_test.cc)
  target_compile_definitions(onnx_tests PRIVATE TRAJCAST_FIRMWARE_SIM_PATH="$<TARGET_FILE:firmware_sim>")
  add_dependencies(onnx_tests firmware_sim)
endif()
