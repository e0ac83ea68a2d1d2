# hal/: the interfaces the firmware talks through (actuator bus, clock,
# watchdog, trace), the static schedule and cyclic loop, and the Linux
# platform pieces (POSIX clock, real-time setup). May use core/ types only.
add_library(osftde_hal STATIC src/realtime.cpp)
add_library(osftde::hal ALIAS osftde_hal)
target_include_directories(osftde_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_hal PUBLIC osftde::core)
target_compile_options(osftde_hal PRIVATE ${OSFTDE_WARNINGS})
