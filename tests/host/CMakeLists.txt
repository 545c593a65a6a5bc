# The host library: PNG charts (ticks, rendering, the font) and the plot header alone.
trajcast_add_test_suite(host_tests SOURCES ticks_test.cc chart_test.cc font_test.cc header_plot_h.cc
                        LIBS trajcast_host LABELS host)

# Each program's --version is the CMake project's version and the runtime's model schema version.
foreach(program trajcast firmware_sim)
  if(TARGET ${program})
    add_test(NAME host.version.${program}_version_is_the_project_version
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:${program}> -DNAME=${program} -DVERSION=${PROJECT_VERSION}
                     -DFORECASTER_H=${PROJECT_SOURCE_DIR}/runtime/include/trajcast/forecaster.h
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/check_version.cmake)
    set_tests_properties(host.version.${program}_version_is_the_project_version PROPERTIES LABELS host)
  endif()
endforeach()
