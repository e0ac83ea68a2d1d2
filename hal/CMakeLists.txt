# hal/: the portable interfaces the firmware talks through (actuator bus, CAN
# interface, clock, watchdog, trace), the static schedule and cyclic loop, the
# CANopen protocol (codecs, CiA 402, joint map, bus load, the master). No OS
# header: it builds for a microcontroller as well. May use core/ types only.
# hal/linux/: the Linux implementations behind those interfaces (SocketCAN,
# POSIX clock, real-time setup), in the spirit of ArduPilot's AP_HAL_Linux.
add_library(osftde_hal STATIC
  src/canopen/protocol.cpp src/canopen/cia402.cpp src/canopen/pdo.cpp src/canopen/joint_map.cpp
  src/canopen/bus_load.cpp src/canopen/sdo_client.cpp src/canopen/master.cpp)
add_library(osftde::hal ALIAS osftde_hal)
target_include_directories(osftde_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_hal PUBLIC osftde::core)
target_compile_options(osftde_hal PRIVATE ${OSFTDE_WARNINGS} -fno-exceptions -fno-rtti)

add_subdirectory(linux)
