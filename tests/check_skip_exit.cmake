# cmake -DEXE=skip_fixture -P check_skip_exit.cmake: the skip exit of tests/support/doctest_main.cc.
# A case that calls TRAJCAST_SKIP exits 77 (CTest: skipped), a passing case 0, a failing case 1, and
# a run of a skipping and a passing case 0 (not every case that ran skipped).
foreach(pair "skips=77" "passes=0" "fails=1" "skips,passes=0" "skips,fails=1")
  string(REPLACE "=" ";" pair "${pair}")
  list(GET pair 0 cases)
  list(GET pair 1 want)
  execute_process(COMMAND ${EXE} --test-case=${cases} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc STREQUAL want)
    message(FATAL_ERROR "skip_fixture --test-case=${cases} exited ${rc}, expected ${want}:\n${out}")
  endif()
  if(cases STREQUAL "skips" AND NOT out MATCHES "SKIPPED \\(needs data:no_such_file\\): the fixture always skips")
    message(FATAL_ERROR "the skipping case did not print its SKIPPED (needs ...) line:\n${out}")
  endif()
endforeach()
message(STATUS "skip exit codes as expected")
