# `trajcast simulate` runs the same simulator as `firmware_sim`: a small random model, a two-track
# CSV, one replay; the report must exist and hold the required keys.
# -DTRAJCAST=<exe> -DMAKE_MODEL=<exe> -DWORK_DIR=<dir>
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(COMMAND ${MAKE_MODEL} small ${WORK_DIR}/model.tcm RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "could not write the test model")
endif()
set(csv "sequence,track_id,frame,cx,cy,w,h\n")
foreach(f RANGE 0 29)
  math(EXPR x "100 + 3 * ${f}")
  math(EXPR y "400 - 2 * ${f}")
  string(APPEND csv "s,1,${f},${x},200,40,30\ns,2,${f},300,${y},40,30\n")
endforeach()
file(WRITE ${WORK_DIR}/tracks.csv "${csv}")
execute_process(COMMAND ${TRAJCAST} simulate --model ${WORK_DIR}/model.tcm --tracks ${WORK_DIR}/tracks.csv
                        --report ${WORK_DIR}/report.json --drop 0.1 --seed 2
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "trajcast simulate failed (${rc}): ${err}")
endif()
file(READ ${WORK_DIR}/report.json report)
foreach(key frames forecasts vehicles_max deadline_us deadline_misses degraded_forecasts latency_us
            work_per_forecast heap_allocations_after_init arena_bytes ade fde)
  string(JSON value ERROR_VARIABLE missing GET "${report}" ${key})
  if(missing)
    message(FATAL_ERROR "report.json has no key ${key}")
  endif()
endforeach()
string(JSON allocs GET "${report}" heap_allocations_after_init)
string(JSON frames GET "${report}" frames)
if(NOT allocs EQUAL 0 OR NOT frames EQUAL 30)
  message(FATAL_ERROR "unexpected report: allocations ${allocs}, frames ${frames}")
endif()
# A bad flag is a usage error (exit 2) and writes nothing.
file(REMOVE ${WORK_DIR}/report.json)
execute_process(COMMAND ${TRAJCAST} simulate --model ${WORK_DIR}/model.tcm --tracks ${WORK_DIR}/tracks.csv
                        --report ${WORK_DIR}/report.json --drop 2 RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 2 OR EXISTS ${WORK_DIR}/report.json)
  message(FATAL_ERROR "--drop 2 gave exit ${rc} or wrote a report")
endif()
