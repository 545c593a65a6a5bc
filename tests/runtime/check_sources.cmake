# cmake -DDIR=runtime -P check_sources.cmake: the runtime's sources include nothing an ECU build
# must not have, and call neither the heap nor throw (comments are ignored).
file(GLOB_RECURSE files ${DIR}/*.h ${DIR}/*.cc ${DIR}/*.c ${DIR}/*.inc)
set(bad "")
foreach(f IN LISTS files)
  file(STRINGS ${f} lines)
  set(n 0)
  foreach(line IN LISTS lines)
    math(EXPR n "${n} + 1")
    if(line MATCHES "^[ \t]*(//|/\\*|\\*)")
      continue()
    endif()
    string(REGEX REPLACE "//.*$" "" code "${line}")
    string(REGEX REPLACE "/\\*.*(\\*/|$)" "" code "${code}")
    if(code MATCHES "#include *<(iostream|fstream|sstream|thread|mutex|chrono|opencv2|Eigen|vector|string|memory|map|functional)>"
       OR code MATCHES "(^|[^A-Za-z_])(malloc|calloc|realloc|free) *\\("
       OR code MATCHES "(^|[^A-Za-z_])throw([^A-Za-z_]|$)" OR code MATCHES "(^|[^A-Za-z_])try *\\{"
       OR code MATCHES "(^|[^A-Za-z_])new +[A-Za-z_][A-Za-z_0-9:]*[ ({]" AND NOT code MATCHES "new +\\(")
      list(APPEND bad "${f}:${n}: ${line}")
    endif()
  endforeach()
endforeach()
if(bad)
  string(REPLACE ";" "\n" bad "${bad}")
  message(FATAL_ERROR "runtime/ uses what an ECU build must not:\n${bad}")
endif()
