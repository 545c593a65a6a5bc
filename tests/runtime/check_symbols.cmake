# cmake -DNM=nm -DLIB=lib.a -DEXPECT=clean|dirty -P check_symbols.cmake
# EXPECT=clean: fails when an object of LIB references the heap (every operator new and delete,
# new[] and the aligned forms included; malloc, calloc, realloc, free, aligned_alloc,
# posix_memalign, memalign, valloc, pvalloc, strdup, strndup), exceptions, RTTI, iostream, threads
# or clocks.
# EXPECT=dirty (the positive control, purity_positive_control.cc): fails unless EVERY forbidden
# name below is found, so no entry of the list can silently stop matching.
execute_process(COMMAND ${NM} -C -u ${LIB} OUTPUT_VARIABLE undefined RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${LIB}")
endif()
# Regular expressions, each matched as a whole word of a demangled undefined symbol (so a name
# with a suffix, __gxx_personality_v0 or pthread_create, needs its suffix in the expression).
set(forbidden "operator new" "operator new\\[\\]" "operator new(\\[\\])?\\([^)]*std::align_val_t"
    "operator delete" "operator delete\\[\\]" "malloc" "calloc" "realloc" "free" "aligned_alloc"
    "posix_memalign" "memalign" "valloc" "pvalloc" "strdup" "strndup" "__cxa_throw"
    "__cxa_allocate_exception" "__gxx_personality[A-Za-z_0-9]*" "__cxa_guard_acquire" "__dynamic_cast"
    "typeinfo" "std::ios_base" "std::basic_ostream" "std::cout" "std::cerr" "pthread_[A-Za-z_0-9]+" "clock_gettime"
    "std::chrono")
set(found "")
set(matched "")
string(REPLACE "\n" ";" lines "${undefined}")
foreach(line IN LISTS lines)
  string(STRIP "${line}" sym)
  string(REGEX REPLACE "^U " "" sym "${sym}")
  set(i 0)
  foreach(f IN LISTS forbidden)
    if(sym MATCHES "^${f}([^A-Za-z_0-9]|$)" OR sym MATCHES "[^A-Za-z_0-9]${f}([^A-Za-z_0-9]|$)")
      list(APPEND found "${sym}")
      list(APPEND matched ${i})
    endif()
    math(EXPR i "${i} + 1")
  endforeach()
endforeach()
list(REMOVE_DUPLICATES found)
if(EXPECT STREQUAL "clean" AND found)
  string(REPLACE ";" "\n  " found "${found}")
  message(FATAL_ERROR "${LIB} references forbidden symbols:\n  ${found}")
elseif(EXPECT STREQUAL "dirty")
  set(missing "")
  set(i 0)
  foreach(f IN LISTS forbidden)
    list(FIND matched ${i} at)
    if(at EQUAL -1)
      list(APPEND missing "${f}")
    endif()
    math(EXPR i "${i} + 1")
  endforeach()
  if(missing)
    string(REPLACE ";" "\n  " missing "${missing}")
    message(FATAL_ERROR "positive control ${LIB}: the symbol check did not find\n  ${missing}\n"
                        "(the check or the control is broken)")
  endif()
endif()
list(LENGTH found n)
message(STATUS "${LIB}: ${n} forbidden symbol(s) (expected ${EXPECT})")
