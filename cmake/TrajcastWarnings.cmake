# trajcast_set_warnings(target): the project's warning set, errors when TRAJCAST_WERROR is on.
function(trajcast_set_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
      $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor>)
    if(TRAJCAST_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()

# trajcast_host_target(target): host-only code (toolchain, simulator, benchmarks) may use the
# build machine's vector units; the runtime never gets this flag.
function(trajcast_host_target target)
  if(TRAJCAST_NATIVE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -march=native)
  endif()
endfunction()
