# The Linux implementations of hal/'s interfaces: POSIX clock, real-time setup,
# SocketCAN. May use hal/ and core/ types, and the OS.
add_library(osftde_hal_linux STATIC src/realtime.cpp src/socketcan.cpp)
add_library(osftde::hal_linux ALIAS osftde_hal_linux)
target_include_directories(osftde_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_hal_linux PUBLIC osftde::hal)
target_compile_options(osftde_hal_linux PRIVATE ${OSFTDE_WARNINGS})
