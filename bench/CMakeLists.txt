# Benchmarks: never part of the default build's tests. Each prints its figure as a ratio against
# a peer measured in the same run. Peers are optional; a missing peer is reported, not faked.
# train and bootstrap measure toolchain code, so they need TRAJCAST_BUILD_TOOLCHAIN; runtime
# needs only the runtime and formats.
add_subdirectory(runtime)
if(TRAJCAST_BUILD_TOOLCHAIN)
  foreach(part train bootstrap)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
      add_subdirectory(${part})
    endif()
  endforeach()
endif()
