# The smallest programs that use the product: the core alone (quoted whole in
# core/README.md) and a controller in the firmware's loop. Built and run by the
# test command (label unit), so that what the docs show compiles and works.
add_executable(example_core_step core_step.cpp)
target_link_libraries(example_core_step PRIVATE osftde::core osftde::generated)
target_compile_options(example_core_step PRIVATE ${OSFTDE_CORE_WARNINGS})

add_executable(example_control_loop control_loop.cpp)
target_link_libraries(example_control_loop PRIVATE osftde::sim osftde::hal osftde::generated)
target_compile_options(example_control_loop PRIVATE ${OSFTDE_WARNINGS})

if(OSFTDE_BUILD_TESTS)
  add_test(NAME examples.core_step COMMAND example_core_step)
  add_test(NAME examples.control_loop COMMAND example_control_loop)
  set_tests_properties(examples.core_step examples.control_loop PROPERTIES LABELS unit TIMEOUT 60)
endif()
