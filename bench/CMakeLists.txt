# Benchmarks: never part of the default build's tests. Each prints its figure as a ratio against
# a peer measured in the same run. Peers are optional; a missing peer is reported, not faked.
# runtime and speed need only the runtime, formats and the exporter's folding; train and
# bootstrap measure toolchain code, so they need TRAJCAST_BUILD_TOOLCHAIN.
set(parts runtime speed)
if(TRAJCAST_BUILD_TOOLCHAIN)
  list(APPEND parts train bootstrap)
endif()
foreach(part ${parts})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
