# The exporter on runs the trainer writes: ensembles (schema 1.6) and the best-member form.
trajcast_add_test_suite(export_tests
  SOURCES ensemble_export_test.cc
  LIBS trajcast_train trajcast_export trajcast_formats trajcast_runtime
  LABELS export)
