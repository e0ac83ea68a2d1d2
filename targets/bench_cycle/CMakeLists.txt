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

add_executable(bench_cycle main.cpp harness.cpp ${bench_chain_objects})
target_link_libraries(bench_cycle PRIVATE osftde::core)
target_include_directories(bench_cycle PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(bench_cycle PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
if(OSFTDE_BENCH_HAVE_CALLGRIND_H)
  target_compile_definitions(bench_cycle PRIVATE BENCH_HAVE_CALLGRIND_H=1)
endif()
