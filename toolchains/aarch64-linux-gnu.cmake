# CMake toolchain file: aarch64 (arm64) Linux with Debian's cross toolchain
# (g++-aarch64-linux-gnu: GCC 12, glibc 2.36 and libstdc++ for arm64).
# Executables are linked statically, so that qemu-aarch64 (qemu-user) runs them
# on an x86-64 host without an arm64 root file system.
#
#   cmake --preset aarch64-linux      (or -DCMAKE_TOOLCHAIN_FILE=toolchains/aarch64-linux-gnu.cmake)
#
# OSFTDE_AARCH64_COMPILER=gcc (default) compiles with aarch64-linux-gnu-g++;
# =clang with the host's clang++ --target=aarch64-linux-gnu against the same
# cross GCC's headers, libraries and linker (clang finds them by itself). The
# test command's cross build uses clang: it compiles these Eigen-heavy sources
# in less than half of GCC's CPU time (tests/unit/test_controllers.cpp: GCC
# -O1 47 s, clang -O1 30 s, clang -O0 22 s of user time, README "Tests"); GCC
# -Werror still compiles the core in the test command through the Cortex-M7 image.
#
# Debian 12 packages: g++-aarch64-linux-gnu (and clang for =clang); qemu-user runs the results.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(OSFTDE_AARCH64_COMPILER gcc CACHE STRING "Compiler of the aarch64 build: gcc (aarch64-linux-gnu-g++) or clang")
# try_compile projects (the compiler checks) see the same choice.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES OSFTDE_AARCH64_COMPILER)
find_program(OSFTDE_AARCH64_GXX aarch64-linux-gnu-g++)
if(NOT OSFTDE_AARCH64_GXX)
  message(FATAL_ERROR "aarch64-linux-gnu-g++ not found: apt-get install g++-aarch64-linux-gnu")
endif()
get_filename_component(_osftde_aarch64_bin ${OSFTDE_AARCH64_GXX} DIRECTORY)
if(OSFTDE_AARCH64_COMPILER STREQUAL "gcc")
  set(CMAKE_C_COMPILER ${_osftde_aarch64_bin}/aarch64-linux-gnu-gcc)
  set(CMAKE_CXX_COMPILER ${_osftde_aarch64_bin}/aarch64-linux-gnu-g++)
elseif(OSFTDE_AARCH64_COMPILER STREQUAL "clang")
  find_program(OSFTDE_AARCH64_CLANG clang)
  find_program(OSFTDE_AARCH64_CLANGXX clang++)
  if(NOT OSFTDE_AARCH64_CLANGXX)
    message(FATAL_ERROR "OSFTDE_AARCH64_COMPILER=clang: clang++ not found: apt-get install clang")
  endif()
  set(CMAKE_C_COMPILER ${OSFTDE_AARCH64_CLANG})
  set(CMAKE_CXX_COMPILER ${OSFTDE_AARCH64_CLANGXX})
  set(CMAKE_C_COMPILER_TARGET aarch64-linux-gnu)
  set(CMAKE_CXX_COMPILER_TARGET aarch64-linux-gnu)
else()
  message(FATAL_ERROR "OSFTDE_AARCH64_COMPILER is gcc or clang, not '${OSFTDE_AARCH64_COMPILER}'")
endif()
set(CMAKE_EXE_LINKER_FLAGS_INIT "-static")
# Run a target executable where CMake needs to (try_run, tests): through QEMU.
find_program(OSFTDE_QEMU_AARCH64 qemu-aarch64)
if(OSFTDE_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${OSFTDE_QEMU_AARCH64})
endif()

# Headers and libraries of the target only (Debian's cross packages put them
# in /usr/aarch64-linux-gnu, where the compiler looks by itself); programs from
# the host. Eigen is header-only and the same for every target: its CMake
# package is looked up on the host.
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
