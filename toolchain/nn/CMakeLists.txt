# trajcast_nn: the paper's 1-D CNN on Eigen (forward, backward, Adam, checkpoints, export layout).
add_library(trajcast_nn STATIC cnn.cc layers.cc adam.cc checkpoint_io.cc thread_pool.cc)
add_library(trajcast::nn ALIAS trajcast_nn)
target_include_directories(trajcast_nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_nn PUBLIC Eigen3::Eigen trajcast_formats PRIVATE Threads::Threads)
# These are PUBLIC on purpose: Eigen's GEMM is inline template code, and every translation unit
# that instantiates it must compile it the same way, or the linker may keep one SSE-only or
# OpenMP-parallel copy for all of them (an ODR violation that silently changes the speed).
#  - thread_pool.h splits products over its own thread pool, never Eigen's (which busy-waits).
#  - -march=native: the host's vector units (AVX-512 here) for every Eigen user.
target_compile_definitions(trajcast_nn PUBLIC EIGEN_DONT_PARALLELIZE)
if(TRAJCAST_NATIVE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(trajcast_nn PUBLIC -march=native)
endif()
# GCC 12 reports a false -Wmaybe-uninitialized inside its own AVX-512 intrinsics when Eigen's
# GEMM packing is inlined (-march=native on AVX-512 machines); PUBLIC so every user of Eigen
# products through cnn.h builds with -Werror too.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(trajcast_nn PUBLIC -Wno-maybe-uninitialized)
endif()
# The training hot loop: always optimise fully, whatever the build type.
target_compile_options(trajcast_nn PRIVATE -O3)
trajcast_set_warnings(trajcast_nn)
trajcast_host_target(trajcast_nn)
