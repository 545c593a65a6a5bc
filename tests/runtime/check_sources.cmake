# cmake -DDIR=runtime -P check_sources.cmake: the runtime's sources include nothing an ECU build
# must not have, and call neither the heap nor throw (comments and string literals are ignored).
# Forbidden: the heap (malloc, calloc, realloc, free, aligned_alloc, posix_memalign, memalign,
# valloc, pvalloc, strdup, strndup; new-expressions, new[] and nothrow/aligned new; any use of
# operator new or operator delete), throw and try, and the headers below. Placement new on caller
# memory (`new (p) T`) is allowed.
# -DEACH=ON (the positive control): every file under DIR must be flagged, so each construct has its
# own fixture file that proves the check finds it.
file(GLOB_RECURSE files ${DIR}/*.h ${DIR}/*.cc ${DIR}/*.c ${DIR}/*.inc)
set(bad "")
set(clean_files "")
set(heap_calls "malloc|calloc|realloc|free|aligned_alloc|posix_memalign|memalign|valloc|pvalloc|strdup|strndup")
foreach(f IN LISTS files)
  # One list item per line: ';' (a CMake list separator) is swapped out first, so line numbers hold.
  file(READ ${f} text)
  string(REPLACE ";" "<semicolon>" text "${text}")
  string(REPLACE "\n" ";" lines "${text}")
  set(n 0)
  set(hits 0)
  foreach(line IN LISTS lines)
    math(EXPR n "${n} + 1")
    if(line MATCHES "^[ \t]*(//|/\\*|\\*)")
      continue()
    endif()
    string(REGEX REPLACE "\"([^\"\\\\]|\\\\.)*\"" "\"\"" code "${line}")  # string literals
    string(REGEX REPLACE "'([^'\\\\]|\\\\.)*'" "''" code "${code}")       # character literals
    string(REGEX REPLACE "//.*$" "" code "${code}")
    string(REGEX REPLACE "/\\*.*(\\*/|$)" "" code "${code}")
    if(code MATCHES "#include *<(iostream|fstream|sstream|thread|mutex|chrono|opencv2|Eigen|vector|string|memory|map|functional)>"
       OR code MATCHES "(^|[^A-Za-z_0-9:.>])(std::|::)?(${heap_calls}) *\\("
       OR code MATCHES "(^|[^A-Za-z_0-9])operator +(new|delete)([^A-Za-z_0-9]|$)"
       OR code MATCHES "(^|[^A-Za-z_0-9])new +[A-Za-z_:]"
       OR code MATCHES "(^|[^A-Za-z_0-9])new *\\( *(std::)?(nothrow|align_val_t)"
       OR code MATCHES "(^|[^A-Za-z_0-9])throw([^A-Za-z_0-9]|$)" OR code MATCHES "(^|[^A-Za-z_0-9])try *\\{")
      string(REPLACE "<semicolon>" "," shown "${line}")
      list(APPEND bad "${f}:${n}: ${shown}")
      math(EXPR hits "${hits} + 1")
    endif()
  endforeach()
  if(hits EQUAL 0)
    list(APPEND clean_files "${f}")
  endif()
endforeach()
if(EACH)
  list(LENGTH files nfiles)
  if(nfiles EQUAL 0)
    message(FATAL_ERROR "positive control: no fixture files under ${DIR}")
  endif()
  if(clean_files)
    string(REPLACE ";" "\n  " clean_files "${clean_files}")
    message(FATAL_ERROR "positive control: the source check missed the construct in\n  ${clean_files}")
  endif()
  message(STATUS "positive control: all ${nfiles} planted constructs flagged")
elseif(bad)
  string(REPLACE ";" "\n" bad "${bad}")
  message(FATAL_ERROR "runtime/ uses what an ECU build must not:\n${bad}")
endif()
