# Cycle-time benchmark: cost of one control step() of OSFTDE, OSF, the
# pseudo-inverse and the Gauss-principle controllers on planar chains and the
# Panda, timed and FLOP-counted (counting scalar), beside the paper's Table II;
# the same OSF law on DART and on Orocos KDL when found. See main.cpp.
include(CheckIncludeFileCXX)
check_include_file_cxx(valgrind/callgrind.h OSFTDE_BENCH_HAVE_CALLGRIND_H)

# -g1: line tables only (the same code), for callgrind_annotate's source
# lines; full -g (variable locations) would double the compile time.
set(bench_extra_options -g1)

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

# The counting scalar is a header of sim/: its include directory, without
# building the sim library (nothing of it is linked).
add_library(bench_cycle_deps INTERFACE)
# + the generated A_bar headers (the Panda's: sim/step_replay.hpp).
target_link_libraries(bench_cycle_deps INTERFACE osftde::core osftde::generated)
target_include_directories(bench_cycle_deps INTERFACE $<TARGET_PROPERTY:osftde_sim,INTERFACE_INCLUDE_DIRECTORIES>)

add_executable(bench_cycle main.cpp harness.cpp)
# + the command line and the JSON report (targets/common: CLI11, nlohmann-json).
target_link_libraries(bench_cycle PRIVATE bench_cycle_deps osftde_target_common)
target_include_directories(bench_cycle PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(bench_cycle bench_source_revision)
target_compile_options(bench_cycle PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
if(OSFTDE_BENCH_HAVE_CALLGRIND_H)
  target_compile_definitions(bench_cycle PRIVATE BENCH_HAVE_CALLGRIND_H=1)
endif()

# robot_cases.cpp once per robot and family for the timed double rows, with
# the build type's flags, and for the counting-scalar twins of both families
# at -O0 (an operation count does not depend on the optimisation level, and
# optimising them would double the build time); the two smallest robots share
# a unit: what their twins share (the Counted Eigen kernels, the small task
# sizes' eigensolvers) is then compiled once (n = 2 and 3: 36 + 37 CPU-s apart,
# 51 in one unit). Not more: GCC's overload resolution, half of a counting
# unit, grows faster than the unit (n = 2, 3, 5 in one unit: 116 CPU-s against
# 51 + 51 for {2, 3} and {5}). See robot_cases.cpp.
#
# Declared longest first: ninja starts ready objects in the order of the build
# file, and with two cores the last object to start bounds the wall time.
function(bench_rows name counted prioritised gauss)  # ARGN: the robots (2 3 5 7 12 panda)
  set(lib bench_cycle_${name})
  add_library(${lib} OBJECT robot_cases.cpp)
  target_link_libraries(${lib} PRIVATE bench_cycle_deps)
  target_compile_definitions(${lib} PRIVATE BENCH_COUNTED=${counted} BENCH_PRIORITISED=${prioritised}
                                            BENCH_GAUSS=${gauss})
  foreach(robot ${ARGN})
    string(TOUPPER "${robot}" robot)
    target_compile_definitions(${lib} PRIVATE BENCH_ROBOT_${robot})
  endforeach()
  if(counted)
    target_compile_options(${lib} PRIVATE ${OSFTDE_WARNINGS} -O0)
  else()
    target_compile_options(${lib} PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
  endif()
endfunction()
bench_rows(12_counted 1 1 1 12)
bench_rows(panda_counted 1 1 1 panda)
bench_rows(panda_prioritised 0 1 0 panda)
bench_rows(12_gauss 0 0 1 12)
bench_rows(12_prioritised 0 1 0 12)
bench_rows(7_counted 1 1 1 7)
bench_rows(5_counted 1 1 1 5)
bench_rows(panda_gauss 0 0 1 panda)
# (the smaller chains' timed rows after the peers, below)
# The peers: the OSF law on a general-purpose dynamics library a user might
# otherwise pick, so the report shows what the fixed-size kernels buy.
# Optional: built only when the library is found, never needed by the tests or
# the firmware; only their own translation unit includes the library (main.cpp
# sees OSFTDE_BENCH_HAVE_*). Their headers are in /usr/include, a system
# include directory, so they compile under the same warning set without
# warnings of theirs; nothing is relaxed for these files.
function(bench_peer name source)
  add_library(bench_cycle_${name} OBJECT ${source})
  target_link_libraries(bench_cycle_${name} PRIVATE bench_cycle_deps ${ARGN})
  target_compile_options(bench_cycle_${name} PRIVATE ${OSFTDE_WARNINGS} ${bench_extra_options})
  target_link_libraries(bench_cycle PRIVATE $<LINK_ONLY:${ARGN}>)  # no compile flags of theirs for main.cpp
endfunction()

# DART (libdart-dev, the osf_dart rows). Its config (DARTFindBoost.cmake) calls
# add_definitions(-DBOOST_TEST_DYN_LINK) for the whole directory: take it back,
# so that finding DART does not change the flags of the other translation units.
find_package(DART 6.12 CONFIG QUIET COMPONENTS dart)
remove_definitions(-DBOOST_TEST_DYN_LINK)
if(DART_FOUND AND TARGET dart)
  message(STATUS "bench_cycle: DART ${DART_VERSION} found: building the osf_dart rows")
  bench_peer(dart dart_peer.cpp dart)
  target_compile_definitions(bench_cycle PRIVATE OSFTDE_BENCH_HAVE_DART=1)
else()
  message(STATUS "bench_cycle: DART >= 6.12 not found: no osf_dart rows (apt-get install libdart-dev, then reconfigure)")
endif()

# Orocos KDL (liborocos-kdl-dev, the osf_kdl rows). Debian 12's CMake config
# defines no imported target: orocos_kdl_LIBRARIES is the library's name
# (orocos-kdl), its headers are in /usr/include.
find_package(orocos_kdl 1.4 CONFIG QUIET)
if(orocos_kdl_FOUND)
  message(STATUS "bench_cycle: Orocos KDL ${orocos_kdl_VERSION} found: building the osf_kdl rows")
  bench_peer(kdl kdl_peer.cpp ${orocos_kdl_LIBRARIES})
  target_include_directories(bench_cycle_kdl SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_compile_definitions(bench_cycle PRIVATE OSFTDE_BENCH_HAVE_KDL=1)
else()
  message(STATUS "bench_cycle: Orocos KDL not found: no osf_kdl rows (apt-get install liborocos-kdl-dev, then reconfigure)")
endif()

# The smaller chains, declared last, being the shortest.
bench_rows(2_3_counted 1 1 1 2 3)
foreach(robot 7 5 3 2)
  bench_rows(${robot}_prioritised 0 1 0 ${robot})
  bench_rows(${robot}_gauss 0 0 1 ${robot})
endforeach()

# Linked in 212c5ed's order, not in the order built: per robot the timed
# units before its counting twins, the peers last. A template that a timed
# unit instantiates at -O3 and a counting unit at -O0 (Point<R>'s model,
# mass matrix and Cholesky solve; any kernel the timed step calls out of line)
# is one symbol, and the linker keeps the first copy it meets: the timed
# rows and the twins' inputs stay on the -O3 copies (with the twins first,
# the FLOP counts of the rows whose eigensolver iterates moved).
# And core's compiled instances (the controllers' steps every timed row calls)
# before all of them: a kernel that core's -O3 step calls out of line (GCC's
# inlining decides, and a change of core can flip it) must bind to core's own
# -O3 copy, not to the first counting unit's -O0 one. At e0ccfd7 the Panda
# counting unit's -O0 copy of Eigen's 3x3 copy loop came first and OSFTDE's
# Panda step counted 8,782 instructions instead of 5,822 (callgrind).
target_sources(bench_cycle PRIVATE $<TARGET_OBJECTS:osftde_core>)
foreach(lib 2_prioritised 2_gauss 3_prioritised 3_gauss 2_3_counted 5_prioritised 5_gauss 5_counted
            7_prioritised 7_gauss 7_counted 12_prioritised 12_gauss 12_counted
            panda_prioritised panda_gauss panda_counted dart kdl)
  if(TARGET bench_cycle_${lib})
    target_sources(bench_cycle PRIVATE $<TARGET_OBJECTS:bench_cycle_${lib}>)
  endif()
endforeach()
