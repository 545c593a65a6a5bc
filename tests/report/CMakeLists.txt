# trajcast_report is added by toolchain/CMakeLists.txt; without the toolchain there is nothing to test.
find_package(nlohmann_json 3 REQUIRED)
if(TARGET trajcast_report)
  trajcast_add_test_suite(report_tests SOURCES report_test.cc LIBS trajcast_report trajcast_train trajcast_host trajcast_formats
                          nlohmann_json::nlohmann_json LABELS report)
endif()
