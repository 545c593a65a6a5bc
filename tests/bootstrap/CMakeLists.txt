trajcast_add_test_suite(bootstrap_tests
  SOURCES detector_test.cc failure_test_test.cc pipeline_test.cc
  LIBS trajcast_bootstrap
  LABELS bootstrap)
