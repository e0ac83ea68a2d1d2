# sim/: plant models and the papers' scenarios. May use core/ and hal/.
add_library(osftde_sim STATIC src/paper_case.cpp src/paper_scenario.cpp src/paper_report.cpp src/gauss_scenario.cpp src/contact_scenario.cpp
            src/overactuated_scenario.cpp src/plant_instances.cpp src/sensing_study.cpp)
add_library(osftde::sim ALIAS osftde_sim)
target_include_directories(osftde_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The results' JSON documents (paper_report, gauss_scenario, contact_scenario,
# overactuated_scenario): nlohmann::ordered_json, its forward header in sim's.
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(osftde_sim PUBLIC osftde::core osftde::hal osftde::hal_linux nlohmann_json::nlohmann_json)
target_compile_options(osftde_sim PRIVATE ${OSFTDE_WARNINGS})

# The paper's OSFTDE row in single precision (run_paper_osftde_float): its own
# library, since it links core's float instances, which host_sim does not need.
add_library(osftde_sim_float STATIC src/paper_float.cpp)
add_library(osftde::sim_float ALIAS osftde_sim_float)
target_link_libraries(osftde_sim_float PUBLIC osftde::sim osftde::core_float)
target_compile_options(osftde_sim_float PRIVATE ${OSFTDE_WARNINGS})

# URDF in and out (host only): its own target, so osftde_sim does not depend on
# urdfdom. Debian 12's liburdfdom-dev ships a working CMake package
# (urdfdom::urdfdom_model brings tinyxml and console_bridge); its pkg-config
# file lacks tinyxml.
find_package(urdfdom REQUIRED CONFIG)
add_library(osftde_urdf STATIC src/urdf_model.cpp)
add_library(osftde::urdf ALIAS osftde_urdf)
target_include_directories(osftde_urdf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_urdf PUBLIC osftde::core PRIVATE urdfdom::urdfdom_model)
target_compile_options(osftde_urdf PRIVATE ${OSFTDE_WARNINGS})

# The bus file (host only): a robot's CANopen bus in YAML (docs/bus-file.md),
# read with Debian 12's yaml-cpp 0.7 (its CMake package's target is `yaml-cpp`,
# without a namespace), converted to the master's and the joint map's
# fixed-size configurations, or written as a header for a target without a
# file system.
find_package(yaml-cpp 0.7 CONFIG REQUIRED)
add_library(osftde_bus_file STATIC src/bus_file.cpp)
add_library(osftde::bus_file ALIAS osftde_bus_file)
target_include_directories(osftde_bus_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_bus_file PUBLIC osftde::hal PRIVATE yaml-cpp)
target_compile_options(osftde_bus_file PRIVATE ${OSFTDE_WARNINGS})

# The offline nominal-inertia search (host only, header-only): for the build-time
# tool, which must not wait for the scenarios above to compile.
add_library(osftde_offline INTERFACE)
add_library(osftde::offline ALIAS osftde_offline)
target_include_directories(osftde_offline INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_offline INTERFACE osftde::core)

# The drive emulator: CiA 402 drives of a whole robot over CANopen, running the
# plant in lock-step with the firmware's SYNC (host only; links the SocketCAN
# driver for the executable, the virtual bus for unit tests).
add_library(osftde_drive_emulator STATIC src/emulated_drive.cpp src/drive_emulator.cpp)
add_library(osftde::drive_emulator ALIAS osftde_drive_emulator)
target_include_directories(osftde_drive_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_drive_emulator PUBLIC osftde::core osftde::hal osftde::hal_linux)
target_compile_options(osftde_drive_emulator PRIVATE ${OSFTDE_WARNINGS})
