# sim/: plant models and the papers' scenarios. May use core/ and hal/.
add_library(osftde_sim STATIC src/paper_scenario.cpp src/paper_report.cpp)
add_library(osftde::sim ALIAS osftde_sim)
target_include_directories(osftde_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_sim PUBLIC osftde::core osftde::hal)
target_compile_options(osftde_sim PRIVATE ${OSFTDE_WARNINGS})
