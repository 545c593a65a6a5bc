# trajcast_plot is added by the top-level CMakeLists.txt beside formats/.
if(TARGET trajcast_plot)
  find_package(PNG REQUIRED)
  trajcast_add_test_suite(plot_tests SOURCES ticks_test.cc chart_test.cc font_test.cc header_plot_h.cc
                          LIBS trajcast_plot PNG::PNG LABELS plot)
endif()
