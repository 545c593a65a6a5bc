# The host library: PNG charts (ticks, rendering, the font) and the plot header alone.
trajcast_add_test_suite(host_tests SOURCES ticks_test.cc chart_test.cc font_test.cc header_plot_h.cc
                        LIBS trajcast_host LABELS host)
