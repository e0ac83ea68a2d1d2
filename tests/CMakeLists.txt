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
# Count every malloc-family call made from code linked into the test binaries
# (ours, Eigen's inline code, CppUTest's operator new).
target_link_options(osftde_test_support PUBLIC
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=aligned_alloc -Wl,--wrap=posix_memalign)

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

osftde_add_test_suite(test_kinematics LABEL unit SOURCES unit/test_kinematics.cpp)
osftde_add_test_suite(test_dynamics LABEL unit SOURCES unit/test_dynamics.cpp)
osftde_add_test_suite(test_hierarchy LABEL unit SOURCES unit/test_hierarchy.cpp)
osftde_add_test_suite(test_linalg LABEL unit SOURCES unit/test_linalg.cpp)
osftde_add_test_suite(test_reference LABEL unit SOURCES unit/test_reference.cpp)
osftde_add_test_suite(test_spatial LABEL unit SOURCES unit/test_spatial.cpp)
osftde_add_test_suite(test_gauss LABEL unit SOURCES unit/test_gauss.cpp)
osftde_add_test_suite(test_controllers LABEL unit SOURCES unit/test_controllers.cpp LIBS osftde::sim)
osftde_add_test_suite(test_no_allocation LABEL unit SOURCES unit/test_no_allocation.cpp)
osftde_add_test_suite(test_nominal_inertia LABEL unit SOURCES unit/test_nominal_inertia.cpp LIBS osftde::generated)
osftde_add_test_suite(test_schedule LABEL unit SOURCES unit/test_schedule.cpp LIBS osftde::sim)
osftde_add_test_suite(test_control_task LABEL sim SOURCES sim/test_control_task.cpp LIBS osftde::sim)
osftde_add_test_suite(test_plant LABEL sim SOURCES sim/test_plant.cpp LIBS osftde::sim)
osftde_add_test_suite(test_gauss_scenario LABEL sim SOURCES sim/test_gauss_scenario.cpp LIBS osftde::sim)
osftde_add_test_suite(test_spatial_control LABEL sim SOURCES sim/test_spatial_control.cpp LIBS osftde::sim)
osftde_add_test_suite(test_paper_scenario LABEL sim SOURCES sim/test_paper_scenario.cpp
                      LIBS osftde::sim osftde::generated)

# URDF in and out. test_urdf reads the fixtures in tests/data.
osftde_add_test_suite(test_urdf LABEL unit SOURCES unit/test_urdf.cpp LIBS osftde::urdf)
target_compile_definitions(test_urdf PRIVATE OSFTDE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# The generator end to end: at build time urdf_tool exports the built-in models
# as URDF and imports those files into model headers, which test_urdf_generated
# compiles and compares with the built-in models.
set(urdf_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/urdf_generated)
set(urdf_generated_headers)
foreach(model panda paper_3dof_arm)
  set(urdf_file ${urdf_generated_dir}/${model}.urdf)
  set(header ${urdf_generated_dir}/osftde_generated/${model}_from_urdf.hpp)
  add_custom_command(
    OUTPUT ${urdf_file} ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${urdf_generated_dir}/osftde_generated
    COMMAND urdf_tool export --model ${model} --out ${urdf_file}
    COMMAND urdf_tool import ${urdf_file} --name ${model}_from_urdf --out ${header}
    DEPENDS urdf_tool
    COMMENT "URDF round trip of ${model} through urdf_tool (export, import to a model header)"
    VERBATIM)
  list(APPEND urdf_generated_headers ${header})
endforeach()
osftde_add_test_suite(test_urdf_generated LABEL unit SOURCES unit/test_urdf_generated.cpp ${urdf_generated_headers})
target_include_directories(test_urdf_generated PRIVATE ${urdf_generated_dir})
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
