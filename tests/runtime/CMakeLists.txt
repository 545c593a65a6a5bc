trajcast_add_test_suite(runtime_tests
  SOURCES kernels_test.cc kernels_folded_test.cc kernel_table_test.cc subnormal_test.cc trimmed_taps_test.cc model_check_test.cc forecaster_test.cc no_alloc_test.cc c_api_test.cc folded_test.cc batch_test.cc box_inputs_test.cc
          flatten_test.cc ensemble_test.cc flatten_fold_test.cc
          c_api_smoke.c
  LIBS trajcast_runtime trajcast_runtime_planning trajcast_formats trajcast_fold trajcast_alloc_counter
  LABELS runtime)
# Kernel tests reach the reference kernels, which are internal.
target_include_directories(runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)

# Each public header compiles alone (C++), and trajcast.h and version.h also as C99.
add_library(runtime_header_check OBJECT header_trajcast_h.cc header_forecaster_h.cc header_status_h.cc header_extrapolate_h.cc
            header_version_h.cc header_trajcast_h.c header_version_h.c)
target_link_libraries(runtime_header_check PRIVATE trajcast_runtime)
set_source_files_properties(header_trajcast_h.c header_version_h.c PROPERTIES LANGUAGE C)
trajcast_set_warnings(runtime_header_check)
add_dependencies(runtime_tests runtime_header_check)

# No heap, exceptions, RTTI, iostream, threads or clocks in the runtime's objects; the positive
# control references every forbidden symbol and the check must find each one.
add_library(purity_positive_control STATIC purity_positive_control.cc)
add_test(NAME runtime.symbols.no_heap_exceptions_rtti_iostream
         COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:trajcast_runtime> -DEXPECT=clean
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
add_test(NAME runtime.symbols.positive_control_is_flagged
         COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:purity_positive_control> -DEXPECT=dirty
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
# The source tree of runtime/ has no heap, throw, iostream, threads or clocks either.
add_test(NAME runtime.sources.pure
         COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/runtime -P ${CMAKE_CURRENT_SOURCE_DIR}/check_sources.cmake)
set_tests_properties(runtime.symbols.no_heap_exceptions_rtti_iostream runtime.symbols.positive_control_is_flagged
                     runtime.sources.pure PROPERTIES LABELS runtime)

# An external project finds the installed package and links trajcast::runtime.
add_test(NAME runtime.install.find_package_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer "-DGENERATOR=${CMAKE_GENERATOR}"
                 "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}" "-DLINK_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(runtime.install.find_package_consumer PROPERTIES LABELS runtime RUN_SERIAL ON)
# ... and that source check fires on each construct it forbids (one fixture file per construct,
# every file must be flagged), and passes what only looks like the heap (placement new, text).
add_test(NAME runtime.sources.positive_control_is_flagged
         COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/purity_fixture -DEACH=ON
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_sources.cmake)
add_test(NAME runtime.sources.negative_control_passes
         COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/purity_fixture_clean
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_sources.cmake)
set_tests_properties(runtime.sources.positive_control_is_flagged runtime.sources.negative_control_passes
                     PROPERTIES LABELS runtime)
