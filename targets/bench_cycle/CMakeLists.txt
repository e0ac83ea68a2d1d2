# Cycle-time benchmark: cost of one control step() of OSFTDE, OSF and the
# pseudo-inverse controller for n = 2..12 joints and k = 1..3 tasks, timed and
# FLOP-counted (counting scalar), beside the paper's Table II. See main.cpp.
include(CheckIncludeFileCXX)
check_include_file_cxx(valgrind/callgrind.h OSFTDE_BENCH_HAVE_CALLGRIND_H)

# -g only adds debug information (same code), for callgrind_annotate's source lines.
set(bench_extra_options -g)

# What the report says it was built with.
string(TOUPPER "${CMAKE_BUILD_TYPE}" bench_build_type_upper)
set(BENCH_COMPILER "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
set(BENCH_BUILD_TYPE "${CMAKE_BUILD_TYPE}")
list(JOIN bench_extra_options " " bench_extra_string)
list(JOIN OSFTDE_WARNINGS " " bench_warning_string)
set(BENCH_FLAGS "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${bench_build_type_upper}} -std=c++${CMAKE_CXX_STANDARD} ${bench_extra_string} ${bench_warning_string}")
string(STRIP "${BENCH_FLAGS}" BENCH_FLAGS)
string(REGEX REPLACE "  +" " " BENCH_FLAGS "${BENCH_FLAGS}")
configure_file(bench_build_info.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/bench_build_info.hpp @ONLY)
# ... and which source revision (re-read at every build, see source_revision.cmake).
find_package(Git QUIET)
add_custom_target(bench_source_revision
  COMMAND ${CMAKE_COMMAND} -DGIT=${GIT_EXECUTABLE} -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/bench_source_revision.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/source_revision.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/bench_source_revision.hpp
  COMMENT "bench_cycle: source revision"
  VERBATIM)

# One translation unit per chain length keeps each compile's memory bounded:
# chain_n.cpp (the timed double controllers, build-type flags) and
# chain_count_n.cpp (the counting-scalar twins, -O0: an operation count does not
# depend on the optimisation level, and optimising them would double the build time).
set(bench_chain_objects)
foreach(n RANGE 2 12)
  add_library(bench_cycle_chain_${n} OBJECT chain_n.cpp)
  target_compile_definitions(bench_cycle_chain_${n} PRIVATE BENCH_N=${n})
  target_link_libraries(bench_cycle_chain_${n} PRIVATE osftde::core)
  target_compile_options(bench_cycle_chain_${n} PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
  add_library(bench_cycle_count_${n} OBJECT chain_count_n.cpp)
  target_compile_definitions(bench_cycle_count_${n} PRIVATE BENCH_N=${n})
  target_link_libraries(bench_cycle_count_${n} PRIVATE osftde::core)
  target_compile_options(bench_cycle_count_${n} PRIVATE ${OSFTDE_WARNINGS} -O0)
  list(APPEND bench_chain_objects $<TARGET_OBJECTS:bench_cycle_chain_${n}> $<TARGET_OBJECTS:bench_cycle_count_${n}>)
  # The Gauss-principle rows of the same chain (all four metrics share one
  # controller type per task stack).
  add_library(bench_cycle_gauss_${n} OBJECT gauss_chain_n.cpp)
  target_compile_definitions(bench_cycle_gauss_${n} PRIVATE BENCH_N=${n})
  target_link_libraries(bench_cycle_gauss_${n} PRIVATE osftde::core)
  target_compile_options(bench_cycle_gauss_${n} PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
  add_library(bench_cycle_gauss_count_${n} OBJECT gauss_count_n.cpp)
  target_compile_definitions(bench_cycle_gauss_count_${n} PRIVATE BENCH_N=${n})
  target_link_libraries(bench_cycle_gauss_count_${n} PRIVATE osftde::core)
  target_compile_options(bench_cycle_gauss_count_${n} PRIVATE ${OSFTDE_WARNINGS} -O0)
  list(APPEND bench_chain_objects $<TARGET_OBJECTS:bench_cycle_gauss_${n}> $<TARGET_OBJECTS:bench_cycle_gauss_count_${n}>)
endforeach()

# The Panda (7-DOF) rows: timed double controllers and their counting twins.
add_library(bench_cycle_panda OBJECT panda_case.cpp)
target_link_libraries(bench_cycle_panda PRIVATE osftde::core)
target_compile_options(bench_cycle_panda PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
add_library(bench_cycle_panda_count OBJECT panda_count.cpp)
target_link_libraries(bench_cycle_panda_count PRIVATE osftde::core)
target_compile_options(bench_cycle_panda_count PRIVATE ${OSFTDE_WARNINGS} -O0)
list(APPEND bench_chain_objects $<TARGET_OBJECTS:bench_cycle_panda> $<TARGET_OBJECTS:bench_cycle_panda_count>)

# The osf_dart rows (dart_*.cpp): the OSF law on DART, the general-purpose
# dynamics library a user might otherwise pick (Debian: libdart-dev), so the
# benchmark shows what the fixed-size kernels buy. Optional: built only when
# DART is found, never needed by the tests or the firmware. bench_cycle_dart's
# translation units are the only ones that include DART (main.cpp sees only
# OSFTDE_BENCH_HAVE_DART). DART's headers are in /usr/include, a system include
# directory, so they compile under the same warning set (${OSFTDE_WARNINGS},
# -Werror) without warnings of theirs; nothing is relaxed for these files.
find_package(DART 6.12 CONFIG QUIET COMPONENTS dart)
# DART's config (DARTFindBoost.cmake) calls add_definitions(-DBOOST_TEST_DYN_LINK)
# for the whole directory: take it back, so that finding DART does not change
# the flags (and force a rebuild) of every other bench translation unit.
remove_definitions(-DBOOST_TEST_DYN_LINK)
if(DART_FOUND AND TARGET dart)
  message(STATUS "bench_cycle: DART ${DART_VERSION} found: building the osf_dart rows")
  add_library(bench_cycle_dart OBJECT dart_panda.cpp dart_osf.cpp dart_panda_case.cpp)
  target_link_libraries(bench_cycle_dart PRIVATE osftde::core dart)
  target_compile_options(bench_cycle_dart PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
  list(APPEND bench_chain_objects $<TARGET_OBJECTS:bench_cycle_dart>)
  set(bench_have_dart ON)
else()
  message(STATUS "bench_cycle: DART >= 6.12 not found: no osf_dart rows (apt-get install libdart-dev, then reconfigure)")
  set(bench_have_dart OFF)
endif()

add_executable(bench_cycle main.cpp harness.cpp ${bench_chain_objects})
target_link_libraries(bench_cycle PRIVATE osftde::core)
target_include_directories(bench_cycle PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(bench_cycle bench_source_revision)
target_compile_options(bench_cycle PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
if(OSFTDE_BENCH_HAVE_CALLGRIND_H)
  target_compile_definitions(bench_cycle PRIVATE BENCH_HAVE_CALLGRIND_H=1)
endif()
if(bench_have_dart)
  # Link only; CMake 3.25 still passes the Boost link-mode definitions of DART's
  # dependencies (BOOST_*_DYN_LINK) to main.cpp and harness.cpp, which is harmless.
  target_link_libraries(bench_cycle PRIVATE $<LINK_ONLY:dart>)
  target_compile_definitions(bench_cycle PRIVATE OSFTDE_BENCH_HAVE_DART=1)
endif()
