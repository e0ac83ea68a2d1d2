# targets/: one folder per executable image. Thin: wiring, no logic.

# Every host executable's command line (CLI11) and JSON files (nlohmann-json):
# common/cli.hpp, common/json_file.hpp. Debian 12: libcli11-dev,
# nlohmann-json3-dev, both with their CMake configs.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(osftde_target_common INTERFACE)
target_include_directories(osftde_target_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(osftde_target_common INTERFACE CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(nominal_inertia_tool nominal_inertia_tool/main.cpp)
target_link_libraries(nominal_inertia_tool PRIVATE osftde::offline osftde_target_common)
target_compile_options(nominal_inertia_tool PRIVATE ${OSFTDE_WARNINGS})
if(OSFTDE_SANITIZE)
  # A build-time tool, not the product: without the sanitizers and at -O2 in the
  # sanitized (test) build, where the Panda's two 3^7-posture searches would
  # otherwise take about 19 s each at every clean build (README, "The nominal
  # inertia, offline"). Its arithmetic (sim/nominal_inertia_design.hpp) stays
  # under the sanitizers in unit_tests' NominalInertia group.
  set_property(TARGET nominal_inertia_tool PROPERTY COMPILE_OPTIONS ${OSFTDE_WARNINGS} -O2)
  set_property(TARGET nominal_inertia_tool PROPERTY LINK_OPTIONS "")
endif()

# A_bar for the paper's arm and the Panda, computed offline at build time from
# the model the controller believes in (the grids and criteria:
# cmake/paper_nominal_inertia.cmake, cmake/panda_nominal_inertia.cmake, shared
# with the Cortex-M7 image).
set(OSFTDE_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
include(${PROJECT_SOURCE_DIR}/cmake/paper_nominal_inertia.cmake)
include(${PROJECT_SOURCE_DIR}/cmake/panda_nominal_inertia.cmake)
set(nominal_headers)
# One header osftde_generated/nominal_inertia_<name>.hpp of the tool's output
# for `model` (constant A_bar, or a scheduled table with --schedule-*
# arguments); written only when its content changes, so that a rebuilt tool
# recompiles only what its new numbers reach (ninja's restat).
function(osftde_nominal_inertia name model)
  set(header ${OSFTDE_GENERATED_DIR}/osftde_generated/nominal_inertia_${name}.hpp)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${OSFTDE_GENERATED_DIR}/osftde_generated
    COMMAND nominal_inertia_tool --model ${model} ${ARGN} --name ${name} --out ${header}.new
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${header}.new ${header}
    DEPENDS nominal_inertia_tool
    COMMENT "Choosing the nominal inertia A_bar ${name} (offline TDE stability check)"
    VERBATIM)
  set(nominal_headers ${nominal_headers} ${header} PARENT_SCOPE)
endfunction()
# The constant A_bar of each model the controllers believe in.
foreach(variant paper_arm paper_arm_alternating_5pct)
  osftde_nominal_inertia(${variant} ${variant} ${OSFTDE_NOMINAL_ARGS})
endforeach()
foreach(variant panda panda_alternating_10pct)
  osftde_nominal_inertia(${variant} ${variant} ${OSFTDE_PANDA_NOMINAL_ARGS})
endforeach()
# Beyond the paper: configuration-scheduled A_bar tables (the grids and criteria above).
# The paper's arm, for the model of the sweep's rows (params_5pct: the alternating +5/-5/+5 % model).
osftde_nominal_inertia(paper_arm_alternating_5pct_schedule paper_arm_alternating_5pct ${OSFTDE_NOMINAL_SCHEDULE_ARGS})
# The Panda (exact model), for host_sim's larger figure eights.
osftde_nominal_inertia(panda_schedule panda ${OSFTDE_PANDA_NOMINAL_SCHEDULE_ARGS})
# The Panda stretched through its singular posture (the singular-posture crossing).
osftde_nominal_inertia(panda_stretch_schedule panda ${OSFTDE_PANDA_STRETCH_SCHEDULE_ARGS})
add_custom_target(osftde_nominal_inertia_headers DEPENDS ${nominal_headers})
add_library(osftde_generated INTERFACE)
add_library(osftde::generated ALIAS osftde_generated)
target_include_directories(osftde_generated INTERFACE ${OSFTDE_GENERATED_DIR})
target_link_libraries(osftde_generated INTERFACE osftde::core)
add_dependencies(osftde_generated osftde_nominal_inertia_headers)

add_executable(host_sim host_sim/main.cpp)
target_link_libraries(host_sim PRIVATE osftde::sim osftde::generated osftde_target_common)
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
target_link_libraries(urdf_tool PRIVATE osftde::urdf osftde_target_common)
target_compile_options(urdf_tool PRIVATE ${OSFTDE_WARNINGS})

# The drives of a robot on vcan (sim/drive_emulator): the other side of the HIL bus.
add_executable(drive_emulator drive_emulator/main.cpp)
# --bus FILE: the bus file reader (sim/bus_file.hpp, yaml-cpp; docs/bus-file.md), as the firmware's.
target_link_libraries(drive_emulator PRIVATE osftde::drive_emulator osftde::sim osftde::bus_file osftde_target_common)
target_compile_options(drive_emulator PRIVATE ${OSFTDE_WARNINGS})

# The HIL firmware: the paper's scenario over SocketCAN to CiA 402 drives.
add_executable(firmware firmware/main.cpp firmware/timing.cpp firmware/timing_step.cpp)
target_link_libraries(firmware PRIVATE osftde::sim osftde::generated osftde::hal_linux osftde::bus_file
                                       osftde_target_common)
target_compile_options(firmware PRIVATE ${OSFTDE_WARNINGS})

# OSFTDE under real sensing and friction: the trade-off tables of the README
# (sensing_study --out results).
add_executable(sensing_study sensing_study/main.cpp)
target_link_libraries(sensing_study PRIVATE osftde::sim osftde::generated osftde_target_common)
target_compile_options(sensing_study PRIVATE ${OSFTDE_WARNINGS})

# The soak (README "The soak"): the Panda's figure eight through the loop for
# an hour of simulated time with injected faults and recoveries, checked.
add_executable(soak soak/main.cpp)
target_link_libraries(soak PRIVATE osftde::sim osftde::generated osftde_target_common)
target_compile_options(soak PRIVATE ${OSFTDE_WARNINGS})
