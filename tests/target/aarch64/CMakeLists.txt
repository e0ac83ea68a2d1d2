# The core's unit tests that need no host-only library, cross-built for
# aarch64 Linux (toolchains/aarch64-linux-gnu.cmake, preset aarch64-linux) and
# run under qemu-aarch64 (tests/target/CMakeLists.txt: label target). Built
# only by that cross configure (the top-level CMakeLists.txt stops after this
# folder).
#
# A subset of tests/unit, unchanged: the kinematics, dynamics, linear algebra,
# references, schedule, the task hierarchy (the damped inversion through a
# singular posture: round-off and fused multiply-adds differ by ISA), the
# 3-DOF controllers in double and float, and the Panda's and the
# Gauss-principle suites (spatial chain, the Gauss laws and their closed
# forms, the Gauss controllers, the contact controllers). Not the URDF tests
# (urdfdom) and the nominal-inertia design (host-only, sim/), and not
# test_no_allocation.cpp and test_flop_count.cpp, which include the host
# tool's generated A_bar headers (the Cortex-M7 image, which has no heap at
# all, runs the shipped steps). The counting allocator is linked as on the
# host (--wrap), with its positive control here (test_alloc_counter.cpp).
# CppUTest has no arm64 build in Debian
# 12 that a cross build can link without a multiarch arm64 installation, so
# the sources compile against minitest/ (our stand-in for the macros they
# use, README "Tests"). With clang they compile as one unity translation unit
# (the fixed-size kernels shared by the files instantiated once): 138 s for
# the twelve, where the first seven took 90 s as objects and 52 s as a unit.
set(OSFTDE_CROSS_UNIT_TEST_SOURCES
    unit/test_linalg.cpp unit/test_kinematics.cpp unit/test_dynamics.cpp unit/test_reference.cpp
    unit/test_schedule.cpp unit/test_hierarchy.cpp unit/test_controllers.cpp
    unit/test_spatial.cpp unit/test_gauss.cpp unit/test_gauss_closed_forms.cpp unit/test_gauss_controllers.cpp
    unit/test_contact_controllers.cpp support/alloc_counter.cpp)
list(TRANSFORM OSFTDE_CROSS_UNIT_TEST_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/tests/)

# As in host-debug: Eigen's malloc guard and NaN initialisation, assertions on.
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC EIGEN_INITIALIZE_MATRICES_BY_NAN)

add_library(osftde_cross_instances STATIC instances_planar.cpp instances_panda.cpp)
target_include_directories(osftde_cross_instances PUBLIC ${PROJECT_SOURCE_DIR}/core/include
                           ${PROJECT_SOURCE_DIR}/hal/include ${PROJECT_SOURCE_DIR}/sim/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit)
target_link_libraries(osftde_cross_instances PUBLIC Eigen3::Eigen)
target_compile_options(osftde_cross_instances PRIVATE ${OSFTDE_CORE_WARNINGS} -fno-exceptions -fno-rtti)

add_executable(unit_tests_aarch64 minitest/main.cpp test_alloc_counter.cpp ${OSFTDE_CROSS_UNIT_TEST_SOURCES})
target_include_directories(unit_tests_aarch64 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/minitest
                           ${PROJECT_SOURCE_DIR}/tests/support ${PROJECT_SOURCE_DIR}/tests/unit)
target_link_libraries(unit_tests_aarch64 PRIVATE osftde_cross_instances)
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
