# trajcast_review is added by toolchain/CMakeLists.txt; without the toolchain there is nothing to test.
if(TARGET trajcast_review)
  trajcast_add_test_suite(review_tests SOURCES review_test.cc LIBS trajcast_review trajcast_formats LABELS review)
endif()
