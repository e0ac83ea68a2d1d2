cmake_minimum_required(VERSION 3.22)
project(osftde_firmware VERSION 0.1.0 LANGUAGES CXX)

# Operational Space Formulation with Time-Delay Estimation: firmware core,
# baselines, plant model, scenarios and tests. See README.md and docs/.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(OSFTDE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OSFTDE_EIGEN_MALLOC_GUARD "Define EIGEN_RUNTIME_NO_MALLOC so tests can forbid Eigen heap use" OFF)
option(OSFTDE_EIGEN_NAN_INIT "Define EIGEN_INITIALIZE_MATRICES_BY_NAN: a matrix read before it is written is NaN" OFF)
option(OSFTDE_BUILD_TESTS "Build the CppUTest suites" ON)
# The parts of the test suite that need more than the host's compiler. Off,
# the host part (unit, sim, CANopen, examples, docs) still builds and runs,
# and configure says what is left out; ./osftde.sh test turns both on.
option(OSFTDE_TARGET_TESTS "Cross-build the Cortex-M7 image and the aarch64 unit tests and run them (label target; needs the cross toolchains and QEMU)" OFF)
option(OSFTDE_HIL_TESTS "Run the hardware-in-the-loop checks over vcan (label hil; natively or in a QEMU guest)" OFF)

# The quick loop's compiler cache (preset host-quick): a rebuild whose sources
# did not change in content (a touched header, a switched branch and back)
# compiles nothing again.
option(OSFTDE_CCACHE "Compile through ccache (Debian package ccache), if it is installed" OFF)
if(OSFTDE_CCACHE)
  find_program(OSFTDE_CCACHE_PROGRAM ccache)
  if(OSFTDE_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${OSFTDE_CCACHE_PROGRAM})
  else()
    message(WARNING "OSFTDE_CCACHE=ON but ccache is not installed (apt-get install ccache): compiling without it")
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

if(OSFTDE_SANITIZE)
  # UBSan without its null and object-size checks: ASan already reports a null
  # dereference (SEGV on unknown address 0x0) and every out-of-bounds access,
  # and on Eigen's inlined expression code those two checks cost as much
  # compile time as all the others together (measured: one controller TU
  # 35.5 s with them, 21.5 s without; ASan alone 9.8 s).
  set(OSFTDE_SANITIZERS -fsanitize=address,undefined -fno-sanitize=null,object-size)
  add_compile_options(${OSFTDE_SANITIZERS} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(${OSFTDE_SANITIZERS})
endif()
if(OSFTDE_EIGEN_MALLOC_GUARD)
  # Must be the same in every translation unit (ODR), so it is global.
  add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
endif()
if(OSFTDE_EIGEN_NAN_INIT)
  # Also global (ODR). The controllers' finite checks then catch any use of an
  # uninitialised matrix as a fault in the tests instead of silent garbage.
  add_compile_definitions(EIGEN_INITIALIZE_MATRICES_BY_NAN)
endif()

include(cmake/warnings.cmake)

# A bare-metal cross build (toolchains/arm-none-eabi.cmake; presets cortex-m7,
# cortex-m4f): the images in targets/cortex_m7 only. They compile core/'s and
# sim/'s portable sources themselves; the host libraries (hal/linux, URDF),
# tools and tests are not built.
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  add_subdirectory(targets/cortex_m7)
  return()
endif()

# A Linux cross build (toolchains/aarch64-linux-gnu.cmake; preset aarch64-linux):
# the core's unit tests that need no host-only library, for qemu-aarch64.
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(tests/target/aarch64)
  return()
endif()

include(cmake/host_isa.cmake)  # OSFTDE_HOST_ISA: baseline (SSE2) or x86-64-v3 (AVX2 + FMA)

# Before the folders: examples/ registers its tests too (an add_test before
# enable_testing is dropped without a word).
if(OSFTDE_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(sim)
add_subdirectory(targets)
add_subdirectory(examples)

if(OSFTDE_BUILD_TESTS)
  # The cross builds (Cortex-M7 image, aarch64 unit tests; label target) before
  # the host's test suites: ninja 1.11 starts the ready edges in the order of
  # build.ninja, and these two long single-job edges, listed last, started
  # 490-500 s into a 697 s clean build and ran its last 100 s alone on one of
  # the two cores. Listed first, they start once the A_bar headers they need exist.
  if(OSFTDE_TARGET_TESTS)
    add_subdirectory(tests/target ${CMAKE_BINARY_DIR}/tests/target)
  endif()
  add_subdirectory(tests)
  set(left_out "")
  if(NOT OSFTDE_TARGET_TESTS)
    list(APPEND left_out "the target tests (Cortex-M7 image, aarch64 unit tests: -DOSFTDE_TARGET_TESTS=ON)")
  endif()
  if(NOT OSFTDE_HIL_TESTS)
    list(APPEND left_out "the HIL checks over vcan (-DOSFTDE_HIL_TESTS=ON)")
  endif()
  if(left_out)
    list(JOIN left_out "; " left_out)
    message(STATUS "Tests left out of this build: ${left_out}")
  endif()
endif()
