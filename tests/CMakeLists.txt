# CppUTest suites, one ctest entry per TEST, labelled unit / sim.
# Debian 12's CppUTestConfig.cmake is broken (prefix computed one level too
# deep); its pkg-config file works.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPUTEST REQUIRED IMPORTED_TARGET cpputest)

# An OBJECT library, so the __wrap_* definitions are always linked in (an
# archive member nobody references directly would be skipped).
add_library(osftde_test_support OBJECT support/main.cpp support/alloc_counter.cpp)
target_link_libraries(osftde_test_support PUBLIC PkgConfig::CPPUTEST osftde::core)
target_include_directories(osftde_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
# CppUTest's own leak detector redefines `new` for every file after its
# headers; with the unity builds a later source's standard headers then break
# (and under clang its operator new collides with ASan's; CppUTest asks for
# this define). Leaks are caught by LeakSanitizer in the sanitized test build
# (./osftde.sh test), which checks every test binary at exit; the quick loop
# (no sanitizers) does not check for leaks.
target_compile_definitions(osftde_test_support PUBLIC CPPUTEST_MEM_LEAK_DETECTION_DISABLED)
# Count every malloc-family call made from code linked into the test binaries
# (ours, Eigen's inline code, CppUTest's operator new).
target_link_options(osftde_test_support PUBLIC
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=aligned_alloc -Wl,--wrap=posix_memalign)

# One executable per label: fewer links (each one pulls in ASan, UBSan and
# CppUTest), one ctest entry per TEST all the same.
# Extra flags for unit_tests' own translation units: the checks, not the code
# under test (core/, hal/, sim/, the targets and the other suites keep the
# preset's flags). host-debug sets -O0: these TUs instantiate the fixed-size
# kernels for many sizes and metrics, and clang 14 compiles them in about
# 57 % of the -O1 time (test_gauss.cpp: 29 s against 51 s of CPU) under the
# same sanitizers, while their tests run 1.5x longer (72 s against 48 s of
# CPU). Not the suites that run scenarios (sim_tests, canopen_system_tests):
# their plants are instantiated in the test TU and run 10x slower at -O0.
set(OSFTDE_UNIT_TEST_FLAGS "" CACHE STRING "Extra compile flags of unit_tests' own sources (host-debug: -O0)")
separate_arguments(osftde_unit_test_flags UNIX_COMMAND "${OSFTDE_UNIT_TEST_FLAGS}")

function(osftde_add_test_suite target)
  cmake_parse_arguments(A "" "LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  add_executable(${target} ${A_SOURCES})
  target_link_libraries(${target} PRIVATE osftde_test_support ${A_LIBS})
  target_compile_options(${target} PRIVATE ${OSFTDE_WARNINGS})
  set(list_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_tests.cmake)
  if(NOT EXISTS ${list_file})
    file(WRITE ${list_file} "add_test(${target}.NOT_BUILT ${CMAKE_COMMAND} -E false)\n")
  endif()
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DEXECUTABLE=$<TARGET_FILE:${target}> -DOUT=${list_file} -DNAME=${target}
            -DLABEL=${A_LABEL} -DTIMEOUT=${A_TIMEOUT} -P ${PROJECT_SOURCE_DIR}/cmake/cpputest_discover.cmake
    COMMENT "Listing the tests of ${target}" VERBATIM)
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${list_file})
endfunction()

# The generator end to end: at build time urdf_tool exports the built-in models
# as URDF and imports those files into model headers, which
# unit/test_urdf_generated.cpp compiles and compares with the built-in models.
set(urdf_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/urdf_generated)
set(urdf_generated_headers)
foreach(model panda paper_3dof_arm)
  set(urdf_file ${urdf_generated_dir}/${model}.urdf)
  set(header ${urdf_generated_dir}/osftde_generated/${model}_from_urdf.hpp)
  add_custom_command(
    OUTPUT ${urdf_file} ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${urdf_generated_dir}/osftde_generated
    COMMAND urdf_tool export --model ${model} --out ${urdf_file}
    COMMAND urdf_tool import ${urdf_file} --name ${model}_from_urdf --out ${header}.new
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${header}.new ${header}
    DEPENDS urdf_tool
    COMMENT "URDF round trip of ${model} through urdf_tool (export, import to a model header)"
    VERBATIM)
  list(APPEND urdf_generated_headers ${header})
endforeach()

osftde_add_test_suite(unit_tests LABEL unit
  SOURCES unit/test_kinematics.cpp unit/test_dynamics.cpp unit/test_hierarchy.cpp unit/test_linalg.cpp
          unit/test_reference.cpp unit/test_spatial.cpp unit/test_gauss.cpp unit/test_gauss_closed_forms.cpp
          unit/test_gauss_controllers.cpp unit/test_flop_count.cpp
          unit/test_controllers.cpp unit/test_contact_controllers.cpp
          unit/test_no_allocation.cpp unit/test_nominal_inertia.cpp unit/test_schedule.cpp
          unit/test_urdf.cpp unit/test_urdf_generated.cpp unit/panda_instances.cpp ${urdf_generated_headers}
  LIBS osftde::sim osftde::generated osftde::urdf osftde::core_float)
target_compile_options(unit_tests PRIVATE ${osftde_unit_test_flags})
target_include_directories(unit_tests PRIVATE ${urdf_generated_dir})
# test_urdf reads the fixtures in tests/data (a target definition, so that it
# holds in the unity build's combined sources too).
target_compile_definitions(unit_tests PRIVATE OSFTDE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# unit_tests compiles as two combined translation units (CMake's unity build),
# one per robot family, each about half of the suite's compile time: the
# fixed-size Eigen kernels, solvers and controllers that several files use
# are then instantiated and code-generated once per group instead of once per
# file. Measured (clang 14, host-debug flags, one file including all 18
# sources): 190 CPU-s against 374 for the 18 separate objects. The sources
# keep their file:line in diagnostics and sanitizer reports; their helpers'
# names must be unique across a group (a clash is a compile error, not a
# silent mix-up). panda_instances.cpp stays apart: it defines the Panda
# instances that both groups declare extern (its macro would come too late
# inside a group). -DOSFTDE_UNITY_TESTS=OFF compiles the sources one by one.
option(OSFTDE_UNITY_TESTS "Compile each test suite's sources as a few combined translation units" ON)
if(OSFTDE_UNITY_TESTS)
  set_target_properties(unit_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(
    unit/test_gauss.cpp unit/test_gauss_closed_forms.cpp unit/test_gauss_controllers.cpp
    unit/test_contact_controllers.cpp unit/test_flop_count.cpp unit/test_urdf.cpp unit/test_urdf_generated.cpp
    TARGET_DIRECTORY unit_tests PROPERTIES UNITY_GROUP unit_gauss_panda)
  set_source_files_properties(
    unit/test_spatial.cpp unit/test_hierarchy.cpp unit/test_no_allocation.cpp unit/test_nominal_inertia.cpp
    unit/test_controllers.cpp unit/test_linalg.cpp unit/test_dynamics.cpp unit/test_reference.cpp
    unit/test_kinematics.cpp unit/test_schedule.cpp
    TARGET_DIRECTORY unit_tests PROPERTIES UNITY_GROUP unit_kernels_planar)
endif()

osftde_add_test_suite(sim_tests LABEL sim
  SOURCES sim/test_control_task.cpp sim/test_plant.cpp sim/test_gauss_scenario.cpp sim/test_spatial_control.cpp
          sim/test_paper_scenario.cpp sim/test_timing_contract.cpp sim/test_joint_limits.cpp
          sim/test_sensing.cpp sim/test_singular_posture.cpp sim/test_scheduled_nominal_inertia.cpp
          sim/test_stall_monitor.cpp sim/test_contact.cpp sim/test_contact_scenario.cpp
          sim/test_overactuated_scenario.cpp
  LIBS osftde::sim osftde::sim_float osftde::generated)
# Two groups of sim_tests as above: the Panda's closed loops (their spatial
# controllers and plants at -O1; 82 CPU-s as one unit against 123 s for the
# three objects) and the short scenario checks (mostly headers). The 3-DOF
# loop tests stay apart: each has its own rig under the same names.
if(OSFTDE_UNITY_TESTS)
  set_target_properties(sim_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(sim/test_singular_posture.cpp sim/test_spatial_control.cpp sim/test_contact.cpp
    TARGET_DIRECTORY sim_tests PROPERTIES UNITY_GROUP sim_panda)
  set_source_files_properties(sim/test_plant.cpp sim/test_scheduled_nominal_inertia.cpp sim/test_paper_scenario.cpp
    sim/test_overactuated_scenario.cpp sim/test_gauss_scenario.cpp sim/test_contact_scenario.cpp
    TARGET_DIRECTORY sim_tests PROPERTIES UNITY_GROUP sim_scenarios)
endif()

# The scheduled A_bar: the tool refuses a table with a cell that violates the
# condition (one cell over the whole table's range: energy norm 0.93, above
# the bound 0.5), exit 1 and no header.
add_test(NAME nominal_inertia_tool.schedule_refuses_an_inadmissible_cell
         COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:nominal_inertia_tool>
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/refused_schedule.hpp
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/unit/nominal_inertia_tool_refuses.cmake)
set_tests_properties(nominal_inertia_tool.schedule_refuses_an_inadmissible_cell PROPERTIES LABELS unit)

# The soak (targets/soak, README "The soak") for 2 s of simulated time with a
# fault every ~0.3 s: the same checks as the documented hour, in the test build
# (ASan, the Eigen malloc guard). The hour itself is not part of the test command.
add_test(NAME soak.short COMMAND soak --seconds 2 --fault-every 0.3)
set_tests_properties(soak.short PROPERTIES LABELS sim)

# urdf_tool on a bad URDF: non-zero exit, the error on stderr.
add_test(NAME urdf_tool.import_malformed_fails
         COMMAND urdf_tool import ${CMAKE_CURRENT_SOURCE_DIR}/data/malformed.urdf --name bad
                 --out ${urdf_generated_dir}/bad.hpp)
add_test(NAME urdf_tool.import_malformed_says_where
         COMMAND urdf_tool import ${CMAKE_CURRENT_SOURCE_DIR}/data/malformed.urdf --name bad
                 --out ${urdf_generated_dir}/bad.hpp)
set_tests_properties(urdf_tool.import_malformed_fails PROPERTIES WILL_FAIL TRUE LABELS unit)
set_tests_properties(urdf_tool.import_malformed_says_where PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "malformed.urdf: malformed XML at line 5, column 3")
add_subdirectory(emulator)
add_subdirectory(bus_file)

# firmware / drive_emulator --bus FILE (docs/bus-file.md): the file is read and
# checked while the command line is, before any interface is opened, so these
# run on a machine without CAN. A bad file: the reader's lines as it words them
# (file, line, column, key), exit 2; an option or a robot the file contradicts:
# exit 2 naming both; a good file gets as far as opening the interfaces (named
# here so that none exists: exit 1, the interface named, nothing sent).
set(bus_data ${CMAKE_CURRENT_SOURCE_DIR}/bus_file/data)
set(robots ${PROJECT_SOURCE_DIR}/targets/robots)
function(osftde_expect_exit name rc command expect)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${command}" -DRC=${rc} "-DEXPECT=${expect}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/unit/expect_exit.cmake)
  set_tests_properties(${name} PROPERTIES LABELS unit TIMEOUT 30)
endfunction()
osftde_expect_exit(firmware.bus_file_errors_exit_2 2
  "$<TARGET_FILE:firmware>|--bus|${bus_data}/out_of_range.yml"
  "out_of_range\\.yml:3:16: key 'master\\.sync_period': must be within 0\\.0001\\.\\.0\\.01 s|out_of_range\\.yml:14:49: key 'nodes\\.joint2\\.sign': must be 1 or -1")
osftde_expect_exit(drive_emulator.bus_file_errors_exit_2 2
  "$<TARGET_FILE:drive_emulator>|--bus|${bus_data}/unknown_keys.yml|--robot|paper_3dof"
  "unknown_keys\\.yml:12:5: key 'nodes\\.joint1\\.gear': unknown key \\(did you mean 'gear_ratio'\\?\\)")
osftde_expect_exit(firmware.bus_file_joint_count_mismatch 2
  "$<TARGET_FILE:firmware>|--bus|${robots}/panda/bus.yml|--robot|paper_3dof"
  "--robot: paper_3dof has 3 joints, but --bus [^ ]*targets/robots/panda/bus\\.yml has 7 nodes")
osftde_expect_exit(drive_emulator.bus_file_joint_count_mismatch 2
  "$<TARGET_FILE:drive_emulator>|--bus|${robots}/paper_3dof/bus.yml|--robot|panda"
  "--robot: panda has 7 joints, but --bus [^ ]*targets/robots/paper_3dof/bus\\.yml has 3 nodes")
osftde_expect_exit(firmware.bus_file_contradicting_period 2
  "$<TARGET_FILE:firmware>|--bus|${robots}/paper_3dof/bus.yml|--period|0.002"
  "--period: 0\\.002 s contradicts --bus [^ ]*paper_3dof/bus\\.yml: its master\\.sync_period is 0\\.001 s")
osftde_expect_exit(firmware.bus_file_contradicting_split 2
  "$<TARGET_FILE:firmware>|--bus|${robots}/panda/bus.yml|--robot|panda|--split|3"
  "--split: contradicts --bus [^ ]*panda/bus\\.yml")
osftde_expect_exit(drive_emulator.bus_file_contradicting_node_base 2
  "$<TARGET_FILE:drive_emulator>|--bus|${robots}/panda/bus.yml|--robot|panda|--node-base|2"
  "--node-base: contradicts --bus [^ ]*panda/bus\\.yml")
osftde_expect_exit(firmware.bus_file_iface_count 2
  "$<TARGET_FILE:firmware>|--bus|${robots}/panda/bus.yml|--robot|panda|--iface|vcan0"
  "--iface: 1 name\\(s\\), but --bus [^ ]*panda/bus\\.yml has 2 bus\\(es\\)")
osftde_expect_exit(firmware.bus_file_read_before_opening 1
  "$<TARGET_FILE:firmware>|--bus|${robots}/panda/bus.yml|--robot|panda|--iface|osftde_nocan0,osftde_nocan1"
  "bus file [^ ]*panda/bus\\.yml: 7 drives on osftde_nocan0,osftde_nocan1, period 2\\.000 ms|firmware: [A-Za-z_(), ]*osftde_nocan0")
osftde_expect_exit(drive_emulator.bus_file_read_before_opening 1
  "$<TARGET_FILE:drive_emulator>|--bus|${robots}/panda/bus.yml|--robot|panda|--iface|osftde_nocan0,osftde_nocan1"
  "drive_emulator: [A-Za-z_(), ]*osftde_nocan0")
if(OSFTDE_HIL_TESTS)
  add_subdirectory(hil)
endif()
add_subdirectory(fuzz)
# tests/target (the cross builds and their tests, label target) is added by the
# top-level CMakeLists.txt, before this folder: see there why.

# The docs' measured tables, results/report.md and the examples the Markdown
# quotes, against the results files and sources behind them
# (sim/scripts/report.py; standard library only).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME docs.tables_match_results COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/sim/scripts/report.py check)
set_tests_properties(docs.tables_match_results PROPERTIES LABELS unit TIMEOUT 60)


# The CANopen protocol (hal/): codecs, CiA 402, PDOs, joint map, bus load, the
# master's configuration checks, and the SocketCAN driver's error-frame
# decoding (a pure function, no socket). No Eigen-heavy header: it builds in
# seconds.
osftde_add_test_suite(canopen_tests LABEL unit
  SOURCES canopen/test_canopen_codecs.cpp canopen/test_sdo_client.cpp canopen/test_socketcan_decode.cpp
  LIBS osftde::hal osftde::hal_linux)

# The CANopen master against the drive emulator over the in-memory bus (label
# sim): bring-up, the paper scenario identical to the in-process run through
# the joint map, faults, no allocation.
osftde_add_test_suite(canopen_system_tests LABEL sim
  SOURCES canopen/test_master_emulator.cpp
  LIBS osftde::sim osftde::drive_emulator osftde::generated)

# What the quick loop builds (./osftde.sh quick: ctest -L "unit|sim"): the
# suites and the executables those tests run, not the main job's programs,
# the firmware or the cross builds.
add_custom_target(osftde_quick_tests)
add_dependencies(osftde_quick_tests unit_tests sim_tests canopen_tests canopen_system_tests emulator_tests
                 soak urdf_tool nominal_inertia_tool example_core_step example_control_loop firmware drive_emulator)
