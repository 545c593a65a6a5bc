# Bare-metal Cortex-M7 (FPv5 with double precision, hard float, Thumb-2) with Debian's arm-none-eabi
# GCC and newlib-nano. Builds the runtime library and the semihosting test image for qemu's
# mps2-an500 board (scripts/cross-test cortex-m7).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)  # no startup code until our own is linked
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
# -mfp16-format=ieee: __fp16 is IEEE binary16, so HalfToFloat (runtime/src/kernels/kernels.h) converts
# fp16 weights with FPv5's VCVTB instead of in software.
set(trajcast_m7_flags "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -mfp16-format=ieee -ffunction-sections -fdata-sections")
include(${CMAKE_CURRENT_LIST_DIR}/host_headers.cmake)
set(CMAKE_C_FLAGS_INIT "${CMAKE_C_FLAGS_INIT} ${trajcast_m7_flags}")
# -Wcast-align fires on Arm (strict alignment) at the arena carving in runtime/src/forecaster.cc,
# which is aligned by construction (AlignUp): a warning, not an error, until the runtime casts
# through void* there.
set(CMAKE_CXX_FLAGS_INIT "${CMAKE_CXX_FLAGS_INIT} ${trajcast_m7_flags} -fno-exceptions -fno-rtti -Wno-error=cast-align")
set(CMAKE_EXE_LINKER_FLAGS_INIT "--specs=nano.specs -nostartfiles -Wl,--gc-sections")
