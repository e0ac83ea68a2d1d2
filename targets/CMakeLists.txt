# targets/: one folder per executable image. Thin: wiring, no logic.

add_executable(nominal_inertia_tool nominal_inertia_tool/main.cpp)
target_link_libraries(nominal_inertia_tool PRIVATE osftde::offline)
target_compile_options(nominal_inertia_tool PRIVATE ${OSFTDE_WARNINGS})

# A_bar for the paper's arm, computed offline at build time from the model the
# controller believes in (the grid and criterion: cmake/paper_nominal_inertia.cmake,
# shared with the Cortex-M7 image).
set(OSFTDE_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
include(${PROJECT_SOURCE_DIR}/cmake/paper_nominal_inertia.cmake)
set(nominal_headers)
foreach(variant paper_arm paper_arm_alternating_5pct)
  set(header ${OSFTDE_GENERATED_DIR}/osftde_generated/nominal_inertia_${variant}.hpp)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${OSFTDE_GENERATED_DIR}/osftde_generated
    COMMAND nominal_inertia_tool --model ${variant} ${OSFTDE_NOMINAL_ARGS} --name ${variant} --out ${header}
    DEPENDS nominal_inertia_tool
    COMMENT "Choosing the nominal inertia A_bar for ${variant} (offline TDE stability check)"
    VERBATIM)
  list(APPEND nominal_headers ${header})
endforeach()
add_custom_target(osftde_nominal_inertia_headers DEPENDS ${nominal_headers})
add_library(osftde_generated INTERFACE)
add_library(osftde::generated ALIAS osftde_generated)
target_include_directories(osftde_generated INTERFACE ${OSFTDE_GENERATED_DIR})
target_link_libraries(osftde_generated INTERFACE osftde::core)
add_dependencies(osftde_generated osftde_nominal_inertia_headers)

add_executable(host_sim host_sim/main.cpp)
target_link_libraries(host_sim PRIVATE osftde::sim osftde::generated)
target_compile_options(host_sim PRIVATE ${OSFTDE_WARNINGS})
# Cycle-time benchmark per DOF: a release-build target of its own, not a test
# (the debug/sanitizer preset leaves it out; see README).
option(OSFTDE_BUILD_BENCH "Build the cycle-time benchmark" ON)
if(OSFTDE_BUILD_BENCH)
  add_subdirectory(bench_cycle)
endif()

# URDF in and out (docs/urdf.md): import a URDF into a firmware model header,
# export the built-in models as URDF.
add_executable(urdf_tool urdf_tool/main.cpp)
target_link_libraries(urdf_tool PRIVATE osftde::urdf)
target_compile_options(urdf_tool PRIVATE ${OSFTDE_WARNINGS})

# The drives of a robot on vcan (sim/drive_emulator): the other side of the HIL bus.
add_executable(drive_emulator drive_emulator/main.cpp)
target_link_libraries(drive_emulator PRIVATE osftde::drive_emulator osftde::sim)
target_compile_options(drive_emulator PRIVATE ${OSFTDE_WARNINGS})

# The HIL firmware: the paper's scenario over SocketCAN to CiA 402 drives.
add_executable(firmware firmware/main.cpp firmware/timing.cpp firmware/timing_step.cpp)
target_link_libraries(firmware PRIVATE osftde::sim osftde::generated osftde::hal_linux)
target_compile_options(firmware PRIVATE ${OSFTDE_WARNINGS})

# OSFTDE under real sensing and friction: the trade-off tables of the README
# (sensing_study --out results).
add_executable(sensing_study sensing_study/main.cpp)
target_link_libraries(sensing_study PRIVATE osftde::sim osftde::generated)
target_compile_options(sensing_study PRIVATE ${OSFTDE_WARNINGS})

# The soak (README "The soak"): the Panda's figure eight through the loop for
# an hour of simulated time with injected faults and recoveries, checked.
add_executable(soak soak/main.cpp)
target_link_libraries(soak PRIVATE osftde::sim)
target_compile_options(soak PRIVATE ${OSFTDE_WARNINGS})
