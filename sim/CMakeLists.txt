# sim/: plant models and the papers' scenarios. May use core/ and hal/.
add_library(osftde_sim STATIC src/paper_scenario.cpp src/paper_report.cpp src/gauss_scenario.cpp src/plant_instances.cpp)
add_library(osftde::sim ALIAS osftde_sim)
target_include_directories(osftde_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_sim PUBLIC osftde::core osftde::hal)
target_compile_options(osftde_sim PRIVATE ${OSFTDE_WARNINGS})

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

# The offline nominal-inertia search (host only, header-only): for the build-time
# tool, which must not wait for the scenarios above to compile.
add_library(osftde_offline INTERFACE)
add_library(osftde::offline ALIAS osftde_offline)
target_include_directories(osftde_offline INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_offline INTERFACE osftde::core)
