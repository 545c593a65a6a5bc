# Makes the host's header-only libraries visible to a cross compiler without the rest of
# /usr/include: a folder of symlinks, added with -isystem.
set(trajcast_host_headers ${CMAKE_BINARY_DIR}/host-headers)
foreach(lib flatbuffers doctest)
  if(EXISTS /usr/include/${lib} AND NOT EXISTS ${trajcast_host_headers}/${lib})
    file(MAKE_DIRECTORY ${trajcast_host_headers})
    file(CREATE_LINK /usr/include/${lib} ${trajcast_host_headers}/${lib} SYMBOLIC)
  endif()
endforeach()
set(CMAKE_C_FLAGS_INIT "-isystem ${trajcast_host_headers}")
set(CMAKE_CXX_FLAGS_INIT "-isystem ${trajcast_host_headers}")
