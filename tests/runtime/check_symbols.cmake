# cmake -DNM=nm -DLIB=lib.a -DEXPECT=clean|dirty -P check_symbols.cmake
# Fails when a runtime object references the heap, exceptions, RTTI or iostream (EXPECT=clean), or
# when the positive control does NOT (EXPECT=dirty): the check must be able to fire.
execute_process(COMMAND ${NM} -C -u ${LIB} OUTPUT_VARIABLE undefined RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${LIB}")
endif()
set(forbidden "operator new" "operator delete" "malloc" "calloc" "realloc" "free" "__cxa_throw"
    "__cxa_allocate_exception" "__gxx_personality" "__cxa_guard_acquire" "__dynamic_cast"
    "typeinfo" "std::ios_base" "std::basic_ostream" "std::cout" "std::cerr" "pthread" "clock_gettime"
    "std::chrono")
set(found "")
string(REPLACE "\n" ";" lines "${undefined}")
foreach(line IN LISTS lines)
  string(STRIP "${line}" sym)
  string(REGEX REPLACE "^U " "" sym "${sym}")
  foreach(f IN LISTS forbidden)
    if(sym MATCHES "^${f}([^A-Za-z_]|$)" OR sym MATCHES "[^A-Za-z_]${f}([^A-Za-z_]|$)")
      list(APPEND found "${sym}")
    endif()
  endforeach()
endforeach()
list(REMOVE_DUPLICATES found)
if(EXPECT STREQUAL "clean" AND found)
  message(FATAL_ERROR "${LIB} references forbidden symbols:\n  ${found}")
elseif(EXPECT STREQUAL "dirty" AND NOT found)
  message(FATAL_ERROR "positive control ${LIB} was not flagged: the symbol check is broken")
endif()
list(LENGTH found n)
message(STATUS "${LIB}: ${n} forbidden symbol(s) (expected ${EXPECT})")
