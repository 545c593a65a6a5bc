trajcast_add_test_suite(formats_tests
  SOURCES tracks_csv_test.cc atomic_file_test.cc model_file_test.cc
  LIBS trajcast_formats
  LABELS formats)
