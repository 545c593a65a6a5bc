# Cross-compiles for 64-bit Arm Linux with Debian's g++-aarch64-linux-gnu; tests run under
# qemu-aarch64 with the cross sysroot (scripts/cross-test aarch64).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)   # flatc runs on the build host
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)
# Header-only libraries (FlatBuffers, doctest) come from the host's /usr/include, seen through a
# folder that holds nothing else, so no host libc header shadows the sysroot's.
include(${CMAKE_CURRENT_LIST_DIR}/host_headers.cmake)
