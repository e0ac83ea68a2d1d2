# The Cortex-M7 bare-metal image on QEMU's mps2-an500 (toolchains/arm-none-eabi.cmake,
# preset cortex-m7): the paper's 3-DOF scenario with OSFTDE against the in-process
# plant through the host's loop (sim/paper_case.hpp), SysTick-paced; see README
# "Cortex-M7 image". Built only by a cross configure (the top-level CMakeLists.txt
# stops after this folder).
include(${PROJECT_SOURCE_DIR}/cmake/paper_nominal_inertia.cmake)
include(${PROJECT_SOURCE_DIR}/cmake/panda_nominal_inertia.cmake)

# Budgets: the regions of the linker script (an image that does not fit fails the
# link) and the size report. The board itself has 4 MiB at 0x0 and 4 MiB at
# 0x20000000; these are the part the image is meant for.
set(OSFTDE_M7_FLASH_KIB 256 CACHE STRING "flash budget of the Cortex-M7 image [KiB]")
set(OSFTDE_M7_RAM_KIB 128 CACHE STRING "RAM budget of the Cortex-M7 image (.data + .bss + stack) [KiB]")
set(OSFTDE_M7_STACK_KIB 96 CACHE STRING "main stack reserved in RAM [KiB]")

# A_bar^-1 of the paper's arm from the host tool, as in the host build.
set(OSFTDE_NOMINAL_INERTIA_TOOL "" CACHE FILEPATH
    "host nominal_inertia_tool; empty: built for the host here (ExternalProject)")
set(tool_depends)
if(OSFTDE_NOMINAL_INERTIA_TOOL)
  set(tool ${OSFTDE_NOMINAL_INERTIA_TOOL})
  if(NOT EXISTS ${tool})
    # The host-debug build passes its own tool, built before this project: fine if
    # it does not exist yet at configure time.
    message(STATUS "nominal_inertia_tool ${tool} (built by the host build)")
  endif()
  set(tool_depends ${tool})
else()
  include(ExternalProject)
  set(host_tools_dir ${CMAKE_BINARY_DIR}/host-tools)
  ExternalProject_Add(osftde_host_tools
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${host_tools_dir}
    CMAKE_ARGS -DCMAKE_BUILD_TYPE=Release -DOSFTDE_BUILD_TESTS=OFF -DOSFTDE_BUILD_BENCH=OFF
               -DOSFTDE_HOST_ISA=baseline
    BUILD_COMMAND ${CMAKE_COMMAND} --build ${host_tools_dir} --target nominal_inertia_tool
    INSTALL_COMMAND ""
    BUILD_BYPRODUCTS ${host_tools_dir}/targets/nominal_inertia_tool
    BUILD_ALWAYS OFF)
  set(tool ${host_tools_dir}/targets/nominal_inertia_tool)
  set(tool_depends osftde_host_tools)
endif()
set(generated_dir ${CMAKE_BINARY_DIR}/generated)
# The paper arm's A_bar (main.cpp) and the Panda's (panda_replay.cpp, sim/step_replay.hpp).
set(nominal_headers)
foreach(variant paper_arm panda)
  if(variant STREQUAL "panda")
    set(args ${OSFTDE_PANDA_NOMINAL_ARGS})
  else()
    set(args ${OSFTDE_NOMINAL_ARGS})
  endif()
  set(header ${generated_dir}/osftde_generated/nominal_inertia_${variant}.hpp)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${generated_dir}/osftde_generated
    COMMAND ${tool} --model ${variant} ${args} --name ${variant} --out ${header}.new
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${header}.new ${header}
    DEPENDS ${tool_depends}
    COMMENT "Choosing the nominal inertia A_bar for ${variant} (host tool)"
    VERBATIM)
  list(APPEND nominal_headers ${header})
endforeach()

# Last on every link line of this folder: newlib's libc and libm, libgcc.
set(CMAKE_CXX_STANDARD_LIBRARIES "-Wl,--start-group -lc -lm -lgcc -Wl,--end-group")

configure_file(linker.ld.in ${CMAKE_CURRENT_BINARY_DIR}/osftde_m7.ld @ONLY)

# core/'s headers and sim/'s portable sources, compiled for the target under
# their own warning sets (core/: -Werror with the firmware flags, as on the
# host); of core's compiled instances only the ones the image runs (the paper
# arm's, the Panda target's in double and float).
add_library(osftde_m7_core STATIC instances_paper_arm.cpp instances_panda.cpp)
target_include_directories(osftde_m7_core PUBLIC ${PROJECT_SOURCE_DIR}/core/include)
target_link_libraries(osftde_m7_core PUBLIC Eigen3::Eigen)
target_compile_options(osftde_m7_core PRIVATE ${OSFTDE_CORE_WARNINGS})

add_library(osftde_m7_sim STATIC ${PROJECT_SOURCE_DIR}/sim/src/paper_case.cpp
                                 ${PROJECT_SOURCE_DIR}/sim/src/plant_instances.cpp)
target_include_directories(osftde_m7_sim PUBLIC ${PROJECT_SOURCE_DIR}/sim/include ${PROJECT_SOURCE_DIR}/hal/include)
target_link_libraries(osftde_m7_sim PUBLIC osftde_m7_core)
target_compile_options(osftde_m7_sim PRIVATE ${OSFTDE_WARNINGS})

# A bare-metal image: no start files (startup.cpp is the reset path), no libgloss
# (no _sbrk, no syscalls: semihosting.cpp is the only I/O, no_heap.cpp the
# allocator's traps), no libstdc++/libsupc++ (so operator new has no definition);
# newlib's libc and libm and libgcc last on the line (CMAKE_CXX_STANDARD_LIBRARIES).
function(osftde_m7_image target)
  add_executable(${target} ${ARGN} startup.cpp semihosting.cpp no_heap.cpp)
  set_target_properties(${target} PROPERTIES SUFFIX ".elf")
  target_include_directories(${target} PRIVATE ${generated_dir} ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE osftde_m7_sim)
  target_compile_options(${target} PRIVATE ${OSFTDE_WARNINGS})
  target_link_options(${target} PRIVATE -nostartfiles -nostdlib -T ${CMAKE_CURRENT_BINARY_DIR}/osftde_m7.ld
                      -Wl,--print-memory-usage -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${target}.map)
  set_property(TARGET ${target} APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/osftde_m7.ld)
endfunction()

osftde_m7_image(osftde_m7 main.cpp panda_replay.cpp ${nominal_headers})
add_custom_command(TARGET osftde_m7 POST_BUILD
  COMMAND ${CMAKE_COMMAND} -DSIZE=${CMAKE_SIZE} -DELF=$<TARGET_FILE:osftde_m7> -DFLASH_KIB=${OSFTDE_M7_FLASH_KIB}
          -DRAM_KIB=${OSFTDE_M7_RAM_KIB} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/osftde_m7_size.txt
          -P ${PROJECT_SOURCE_DIR}/cmake/image_size_report.cmake
  VERBATIM)

# The no-heap rule's link probe: an image with one `new`, which must not link
# (tests/target: target.m7_new_fails_link). Not part of `all`.
osftde_m7_image(osftde_m7_new_probe new_probe.cpp)
set_target_properties(osftde_m7_new_probe PROPERTIES EXCLUDE_FROM_ALL ON)
