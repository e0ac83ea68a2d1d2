# The core's unit tests that need no host-only library, cross-built for
# aarch64 Linux (toolchains/aarch64-linux-gnu.cmake, preset aarch64-linux) and
# run under qemu-aarch64 (tests/target/CMakeLists.txt: label target). Built
# only by that cross configure (the top-level CMakeLists.txt stops after this
# folder).
#
# tests/unit's sources, unchanged, but for three: the kinematics, dynamics,
# linear algebra, references, schedule, the task hierarchy (the damped
# inversion through a singular posture: round-off and fused multiply-adds
# differ by ISA), the 3-DOF controllers in double and float, the Panda's and
# the Gauss-principle suites (spatial chain, the Gauss laws and their closed
# forms, the Gauss controllers, the contact controllers), the no-allocation
# proofs and the exact FLOP counts. Not the URDF tests (urdfdom) and the
# nominal-inertia design (the host-only offline tool, sim/). The counting
# allocator is linked as on the host (--wrap).
# CppUTest has no arm64 build in Debian
# 12 that a cross build can link without a multiarch arm64 installation, so
# the sources compile against minitest/ (our stand-in for the macros they
# use, README "Tests"). With clang they compile as one unity translation unit
# (the fixed-size kernels shared by the files instantiated once): 185 s for
# the fourteen, where the first seven took 90 s as objects and 52 s as a unit.
set(OSFTDE_CROSS_UNIT_TEST_SOURCES
    unit/test_linalg.cpp unit/test_kinematics.cpp unit/test_dynamics.cpp unit/test_reference.cpp
    unit/test_schedule.cpp unit/test_hierarchy.cpp unit/test_controllers.cpp
    unit/test_spatial.cpp unit/test_gauss.cpp unit/test_gauss_closed_forms.cpp unit/test_gauss_controllers.cpp
    unit/test_contact_controllers.cpp support/alloc_counter.cpp)
# test_no_allocation.cpp and test_flop_count.cpp include A_bar headers that
# the host's offline tool generates (targets/CMakeLists.txt): numbers chosen on
# the host for every target, as a product build consumes them. The test
# command's cross build is given the host build's directory of them.
set(OSFTDE_GENERATED_INCLUDE_DIR "" CACHE PATH "a host build's generated/ directory (nominal_inertia_tool's A_bar headers)")
# Without them, the counting allocator's positive control comes from
# test_alloc_counter.cpp instead of test_no_allocation.cpp's.
if(OSFTDE_GENERATED_INCLUDE_DIR)
  list(APPEND OSFTDE_CROSS_UNIT_TEST_SOURCES unit/test_no_allocation.cpp unit/test_flop_count.cpp)
  set(alloc_control)
else()
  message(STATUS "aarch64 unit tests without test_no_allocation.cpp and test_flop_count.cpp: they need "
                 "-DOSFTDE_GENERATED_INCLUDE_DIR=<a host build>/generated")
  set(alloc_control test_alloc_counter.cpp)
endif()
list(TRANSFORM OSFTDE_CROSS_UNIT_TEST_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/tests/)

# As in host-debug: Eigen's malloc guard and NaN initialisation, assertions on.
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC EIGEN_INITIALIZE_MATRICES_BY_NAN)

add_library(osftde_cross_instances STATIC instances_planar.cpp instances_panda.cpp)
target_include_directories(osftde_cross_instances PUBLIC ${PROJECT_SOURCE_DIR}/core/include
                           ${PROJECT_SOURCE_DIR}/hal/include ${PROJECT_SOURCE_DIR}/sim/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit)
target_link_libraries(osftde_cross_instances PUBLIC Eigen3::Eigen)
target_compile_options(osftde_cross_instances PRIVATE ${OSFTDE_CORE_WARNINGS} -fno-exceptions -fno-rtti)

add_executable(unit_tests_aarch64 minitest/main.cpp ${alloc_control} ${OSFTDE_CROSS_UNIT_TEST_SOURCES})
target_include_directories(unit_tests_aarch64 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/minitest
                           ${PROJECT_SOURCE_DIR}/tests/support ${PROJECT_SOURCE_DIR}/tests/unit)
target_link_libraries(unit_tests_aarch64 PRIVATE osftde_cross_instances)
if(OSFTDE_GENERATED_INCLUDE_DIR)
  target_include_directories(unit_tests_aarch64 PRIVATE ${OSFTDE_GENERATED_INCLUDE_DIR})
endif()
target_compile_options(unit_tests_aarch64 PRIVATE ${OSFTDE_WARNINGS})
target_link_options(unit_tests_aarch64 PRIVATE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=aligned_alloc -Wl,--wrap=posix_memalign)
# One unity unit with clang (the test command's cross compiler). GCC 12 took
# more than 8 CPU-minutes on that unit before it was stopped, so with GCC (the
# preset's default) the sources stay separate objects.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set_target_properties(unit_tests_aarch64 PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
endif()

# minitest's own check: it must see failures (tests/target: target.aarch64_minitest_catches_failures).
add_executable(minitest_probe minitest/main.cpp minitest/probe.cpp)
target_include_directories(minitest_probe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/minitest)
target_compile_options(minitest_probe PRIVATE ${OSFTDE_WARNINGS})
