# The ECU runtime: C++17 standard headers + header-only FlatBuffers, no heap, no exceptions,
# no RTTI, no iostream, no threads, no clocks (DESIGN.md). Public headers in include/trajcast/.
add_library(trajcast_runtime STATIC
  src/status.cc
  src/model_check.cc
  src/forecaster.cc
  src/c_api.cc
  src/kernels/reference/conv1d.cc
  src/kernels/reference/dense.cc
  src/kernels/reference/global_max_pool.cc
  src/kernels/reference/kernel_set.cc)
add_library(trajcast::runtime ALIAS trajcast_runtime)
set_target_properties(trajcast_runtime PROPERTIES OUTPUT_NAME trajcast_runtime EXPORT_NAME runtime
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(trajcast_runtime
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${TRAJCAST_GENERATED_DIR})
add_dependencies(trajcast_runtime trajcast_schema_gen)
target_compile_features(trajcast_runtime PUBLIC cxx_std_17)
# FLATBUFFERS_NO_ABSOLUTE_PATH_RESOLUTION etc. are irrelevant here: only the Verifier and accessors
# are used. Exceptions and RTTI are off for the runtime itself, not for whoever links it.
target_compile_options(trajcast_runtime PRIVATE -fno-exceptions -fno-rtti -fno-asynchronous-unwind-tables
                       -fno-threadsafe-statics)
trajcast_set_warnings(trajcast_runtime)
# The ECU code also gets implicit-conversion warnings (silent narrowing is a classic field bug).
target_compile_options(trajcast_runtime PRIVATE -Wconversion -Wno-sign-conversion -Wcast-align -Wdouble-promotion)
