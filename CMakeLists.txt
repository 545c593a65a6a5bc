cmake_minimum_required(VERSION 3.20)
project(trajcast VERSION 0.2.0 LANGUAGES C CXX
        DESCRIPTION "Vehicle trajectory forecasting from a dashcam: offline toolchain and ECU runtime")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(TRAJCAST_BUILD_TOOLCHAIN "Build the offline toolchain CLI (needs OpenCV and Eigen)" ON)
option(TRAJCAST_BUILD_FIRMWARE_SIM "Build the firmware simulator" ON)
option(TRAJCAST_BUILD_TESTS "Build the test suite" ON)
option(TRAJCAST_BUILD_BENCH "Build the benchmarks in bench/ (peers optional)" OFF)
option(TRAJCAST_WERROR "Treat compiler warnings as errors" OFF)
option(TRAJCAST_NATIVE "Compile host code (toolchain, benchmarks) with -march=native" ON)
option(TRAJCAST_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; scripts/fuzz)" OFF)
set(TRAJCAST_CROSS "" CACHE STRING "Other-CPU tests in cross/: host, aarch64 or cortex-m7 (scripts/cross-test)")

option(TRAJCAST_CCACHE "Compile through ccache when it is installed" ON)
find_program(TRAJCAST_CCACHE_PROGRAM ccache)
if(TRAJCAST_CCACHE AND TRAJCAST_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${TRAJCAST_CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${TRAJCAST_CCACHE_PROGRAM})
endif()

# A sanitizer build (the asan-ubsan and fuzz presets): tests that cannot run under a sanitizer
# (valgrind) are not registered, and the sanitizer's test environment is in CMakePresets.json.
set(TRAJCAST_SANITIZED OFF)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=")
  set(TRAJCAST_SANITIZED ON)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TrajcastWarnings)

add_subdirectory(schemas)
add_subdirectory(runtime)
# The layers bottom to top (docs/ARCHITECTURE.md).
if(TRAJCAST_BUILD_TOOLCHAIN OR TRAJCAST_BUILD_FIRMWARE_SIM OR TRAJCAST_BUILD_TESTS OR TRAJCAST_BUILD_BENCH OR
   TRAJCAST_BUILD_FUZZ)
  add_subdirectory(formats)   # every file contract: tracks, KITTI labels, decisions, model file
  add_subdirectory(host)      # host-side library: PNG charts, SHA-256, the allocation counter
  # The exporter's folding library is plain C++ on formats (tests and benchmarks fold models too);
  # the exporter itself is built there only with the toolchain, which it sits on top of.
  add_subdirectory(toolchain/export)
endif()
if(TRAJCAST_BUILD_TOOLCHAIN OR TRAJCAST_BUILD_FUZZ)
  add_subdirectory(toolchain/onnx)  # ONNX in and out: the CLI's import/export onnx, and a fuzz target
endif()
if(TRAJCAST_BUILD_FIRMWARE_SIM)
  add_subdirectory(firmware_sim)
endif()
if(TRAJCAST_BUILD_TOOLCHAIN)
  add_subdirectory(toolchain)
endif()
if(TRAJCAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TRAJCAST_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TRAJCAST_BUILD_FUZZ OR TRAJCAST_BUILD_TESTS)
  add_subdirectory(fuzz)  # libFuzzer targets, or (tests on) the replays of fuzz/regressions/
endif()
if(TRAJCAST_CROSS)
  add_subdirectory(cross)  # golden forecasts and the runtime suite on aarch64 and Cortex-M7
endif()

# ---- install: the runtime as a CMake package (find_package(trajcast) -> trajcast::runtime) ----
# Install components: runtime_dev (this block: what an ECU project needs) and tools (trajcast and
# firmware_sim, in their folders); cmake/TrajcastPackaging.cmake makes a Debian package of each.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS trajcast_runtime EXPORT trajcastTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime_dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY runtime/include/trajcast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT runtime_dev
        FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/runtime/include/trajcast/version.h  # generated (runtime/CMakeLists.txt)
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/trajcast COMPONENT runtime_dev)
install(FILES schemas/trajcast_model.fbs DESTINATION ${CMAKE_INSTALL_DATADIR}/trajcast COMPONENT runtime_dev)
install(EXPORT trajcastTargets NAMESPACE trajcast::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trajcast COMPONENT runtime_dev)
configure_package_config_file(cmake/trajcastConfig.cmake.in
        ${CMAKE_CURRENT_BINARY_DIR}/trajcastConfig.cmake
        INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trajcast)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/trajcastConfigVersion.cmake
        COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/trajcastConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/trajcastConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trajcast COMPONENT runtime_dev)
include(TrajcastPackaging)
