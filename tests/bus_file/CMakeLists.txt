# bus_file_tests (unit): the bus file reader (sim/src/bus_file.cpp) on the
# shipped robots' bus files, on the bad files in data/ (one per error), and its
# header writer, whose output one test compiles.
osftde_add_test_suite(bus_file_tests LABEL unit
  SOURCES test_bus_file.cpp
  LIBS osftde::bus_file)
target_compile_definitions(bus_file_tests PRIVATE
  OSFTDE_BUS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  OSFTDE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OSFTDE_BUS_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/generated"
  # The header writer's output is compiled by the test: the compiler and the
  # include directories a generated header needs (osftde::hal's, transitively).
  OSFTDE_BUS_CXX="${CMAKE_CXX_COMPILER}"
  "OSFTDE_BUS_INCLUDES=\"$<JOIN:$<TARGET_PROPERTY:osftde_hal,INTERFACE_INCLUDE_DIRECTORIES>,|>\"")

# ./osftde.sh quick builds osftde_quick_tests (tests/CMakeLists.txt, defined
# after this folder): this suite is part of it.
function(osftde_bus_file_quick_tests)
  if(TARGET osftde_quick_tests)
    add_dependencies(osftde_quick_tests bus_file_tests)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR}/tests CALL osftde_bus_file_quick_tests)
