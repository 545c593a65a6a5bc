trajcast_add_test_suite(bootstrap_tests
  SOURCES detector_test.cc failure_test_test.cc pipeline_test.cc shard_test.cc
  LIBS trajcast_bootstrap
  LABELS bootstrap)
# shard_test.cc runs the CLI (synth, bootstrap --frames, merge).
target_compile_definitions(bootstrap_tests PRIVATE TRAJCAST_CLI_PATH="$<TARGET_FILE:trajcast>")
add_dependencies(bootstrap_tests trajcast)
