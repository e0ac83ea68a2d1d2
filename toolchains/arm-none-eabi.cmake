# CMake toolchain file: GNU Arm Embedded (arm-none-eabi-gcc, newlib), bare metal.
# Which compiler lives here; which CPU flags, in cpu/<OSFTDE_ARM_CPU>.cmake
# (the PX4 split: Toolchain-arm-none-eabi.cmake + one small file per CPU).
#
#   cmake -S . -B build/cortex-m7 -G Ninja \
#         -DCMAKE_TOOLCHAIN_FILE=toolchains/arm-none-eabi.cmake -DOSFTDE_ARM_CPU=cortex-m7
#   (or: cmake --preset cortex-m7)
#
# Debian 12 packages: gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

if(NOT OSFTDE_ARM_CPU)
  set(OSFTDE_ARM_CPU cortex-m7)
endif()
set(OSFTDE_ARM_CPU ${OSFTDE_ARM_CPU} CACHE STRING "CPU flag file under toolchains/cpu/ (cortex-m7, cortex-m4f)")
# try_compile() projects re-read this file: hand them the CPU.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES OSFTDE_ARM_CPU)
if(NOT EXISTS ${CMAKE_CURRENT_LIST_DIR}/cpu/${OSFTDE_ARM_CPU}.cmake)
  message(FATAL_ERROR "toolchains/arm-none-eabi.cmake: no flag file toolchains/cpu/${OSFTDE_ARM_CPU}.cmake")
endif()
include(${CMAKE_CURRENT_LIST_DIR}/cpu/${OSFTDE_ARM_CPU}.cmake)  # sets OSFTDE_CPU_FLAGS

find_program(OSFTDE_ARM_GXX arm-none-eabi-g++)
if(NOT OSFTDE_ARM_GXX)
  message(FATAL_ERROR "arm-none-eabi-g++ not found: apt-get install gcc-arm-none-eabi "
                      "libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib")
endif()
get_filename_component(_osftde_arm_bin ${OSFTDE_ARM_GXX} DIRECTORY)
set(CMAKE_C_COMPILER ${_osftde_arm_bin}/arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER ${_osftde_arm_bin}/arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER ${_osftde_arm_bin}/arm-none-eabi-gcc)
set(CMAKE_OBJCOPY ${_osftde_arm_bin}/arm-none-eabi-objcopy CACHE FILEPATH "")
set(CMAKE_SIZE ${_osftde_arm_bin}/arm-none-eabi-size CACHE FILEPATH "")
# No host libc to run a test executable against: check the compilers with a library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

string(JOIN " " _osftde_cpu_flags ${OSFTDE_CPU_FLAGS})
# Every unit: the CPU, one section per function and object (so --gc-sections
# drops what the image does not reach); C++ without exceptions or RTTI, as
# core/ is built everywhere.
set(CMAKE_C_FLAGS_INIT "${_osftde_cpu_flags} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${_osftde_cpu_flags} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics")
set(CMAKE_ASM_FLAGS_INIT "${_osftde_cpu_flags}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_osftde_cpu_flags} -Wl,--gc-sections")

# Headers and libraries of the target only; programs (the host's tools) from the host.
# Eigen is header-only and the same for every target: its CMake package is
# looked up on the host (CMAKE_FIND_ROOT_PATH is empty: nothing to re-root).
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
