# doctest suites; doctest_discover_tests gives one CTest test per TEST_CASE.
find_package(doctest REQUIRED)
include(doctest)

# The real data of the tests that need it (they skip when it is absent: tests/support/shared_data.h).
set(TRAJCAST_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "The shared data (KITTI labels, videos, detectors) of the tests that need it")

# trajcast_add_test_suite(name SOURCES a.cc ... [LIBS lib ...] [LABELS l ...] [SERIAL] [FIXTURES f])
# SERIAL: the suite's cases run alone (they start threads of their own and time-share badly).
# FIXTURES: CTest fixtures every case requires (run once before them, e.g. files a script writes).
# A case that calls TRAJCAST_SKIP (tests/support/skip.h) exits 77 and CTest reports it skipped.
function(trajcast_add_test_suite name)
  cmake_parse_arguments(ARG "SERIAL" "FIXTURES" "SOURCES;LIBS;LABELS" ${ARGN})
  set(serial OFF)
  if(ARG_SERIAL)
    set(serial ON)
  endif()
  add_executable(${name} ${PROJECT_SOURCE_DIR}/tests/support/doctest_main.cc ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE doctest::doctest ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    TRAJCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TRAJCAST_BINARY_DIR="${PROJECT_BINARY_DIR}"
    TRAJCAST_SHARED_DATA_DIR="${TRAJCAST_SHARED_DATA_DIR}")
  trajcast_set_warnings(${name})
  if(ARG_FIXTURES)  # (an empty property value would shift the PROPERTIES pairs)
    doctest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TEST_PREFIX "${name}: "
                           PROPERTIES LABELS "${ARG_LABELS}" RUN_SERIAL ${serial} SKIP_RETURN_CODE 77
                                      FIXTURES_REQUIRED "${ARG_FIXTURES}")
  else()
    doctest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TEST_PREFIX "${name}: "
                           PROPERTIES LABELS "${ARG_LABELS}" RUN_SERIAL ${serial} SKIP_RETURN_CODE 77)
  endif()
endfunction()

add_subdirectory(runtime)
set(parts formats host architecture)
if(TRAJCAST_BUILD_TOOLCHAIN)
  list(APPEND parts nn train export onnx synth review bootstrap toolchain report browser nothing_lost)
endif()
if(TRAJCAST_BUILD_FIRMWARE_SIM)
  list(APPEND parts firmware_sim)
endif()
if(TRAJCAST_BUILD_TOOLCHAIN AND TRAJCAST_BUILD_FIRMWARE_SIM)
  list(APPEND parts bad_input)  # after firmware_sim: it uses firmware_sim_make_test_model
endif()
foreach(part IN LISTS parts)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

add_test(NAME tests.case_names_are_ctest_safe
         COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR} -DEXCLUDE=name_fixture -P ${CMAKE_CURRENT_SOURCE_DIR}/check_test_names.cmake)
add_test(NAME tests.case_name_check_fires_on_a_semicolon
         COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/support/name_fixture -P ${CMAKE_CURRENT_SOURCE_DIR}/check_test_names.cmake)
set_tests_properties(tests.case_name_check_fires_on_a_semicolon PROPERTIES WILL_FAIL ON)

# Source files stay under 500 lines and functions under 80 unless a `// long: <reason>` comment
# says why (scripts/sizes, universal-ctags); the control: a planted 90-line function must fail it.
find_program(TRAJCAST_PYTHON3 python3 REQUIRED)
add_test(NAME tests.source_sizes_have_reasons COMMAND ${TRAJCAST_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/sizes --check)
add_test(NAME tests.source_size_check_fires_on_a_long_function
         COMMAND ${TRAJCAST_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/sizes --check ${CMAKE_CURRENT_SOURCE_DIR}/support/sizes_fixture)
set_tests_properties(tests.source_size_check_fires_on_a_long_function PROPERTIES WILL_FAIL ON)
set_tests_properties(tests.source_sizes_have_reasons tests.source_size_check_fires_on_a_long_function
                     PROPERTIES LABELS architecture)

# Skips are reported as skipped (tests/support/skip.h): the exit codes of doctest_main.cc, and
# scripts/check-skips (run by scripts/test after ctest) on three JUnit fixtures: a skip whose
# requirement is absent passes; one whose requirement is present, or one that names none, fails.
add_executable(skip_fixture support/doctest_main.cc support/skip_fixture/skip_fixture.cc)
target_include_directories(skip_fixture PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(skip_fixture PRIVATE doctest::doctest)
trajcast_set_warnings(skip_fixture)
add_test(NAME tests.skip_exits_77_and_names_its_requirement
         COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:skip_fixture> -P ${CMAKE_CURRENT_SOURCE_DIR}/check_skip_exit.cmake)
set(skip_fixture_dir ${CMAKE_CURRENT_SOURCE_DIR}/support/skip_fixture)
foreach(what absent present unnamed)
  add_test(NAME tests.check_skips.${what}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-skips ${PROJECT_BINARY_DIR} --junit ${skip_fixture_dir}/${what}.xml
                   --source-dir ${PROJECT_SOURCE_DIR} --data-dir ${skip_fixture_dir})
endforeach()
set_tests_properties(tests.check_skips.present tests.check_skips.unnamed PROPERTIES WILL_FAIL ON)
