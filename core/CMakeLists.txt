# core/: fixed-size control math, header-only templates that depend on Eigen
# alone. The configurations the product ships are compiled once here, under
# the strict firmware flags, and every user links them through osftde::core:
# the controller headers declare them `extern template`, so tests, scenarios
# and benchmarks do not instantiate them again (each one costs a minute or more
# of compile time under the sanitizers).
add_library(osftde_core STATIC src/instances_osftde.cpp src/instances_osf.cpp src/instances_gauss.cpp
            src/instances_overactuated.cpp)
add_library(osftde::core ALIAS osftde_core)
target_include_directories(osftde_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_core PUBLIC Eigen3::Eigen)
target_compile_options(osftde_core PRIVATE ${OSFTDE_CORE_WARNINGS} -fno-exceptions -fno-rtti)

# The float instances (the firmware images' scalar), a library of their own:
# every full build compiles them under the same strict flags, unit_tests
# checks them against double, and the benchmark, which builds only what it
# links, no longer pays their 49 CPU-s. At -O1 in every preset (appended last,
# this wins): GCC 12 at -O3 reports -Warray-bounds inside Eigen's SSE packet
# loads for float 3-vectors (spatial_chain.hpp's cross products), a false
# positive of the optimiser, not of our code; the test preset's sanitizers and
# debug information would only cost build time there.
add_library(osftde_core_float STATIC src/instances_float.cpp)
add_library(osftde::core_float ALIAS osftde_core_float)
target_link_libraries(osftde_core_float PUBLIC osftde_core)
target_compile_options(osftde_core_float PRIVATE ${OSFTDE_CORE_WARNINGS} -fno-exceptions -fno-rtti)
set_source_files_properties(src/instances_float.cpp PROPERTIES COMPILE_OPTIONS "-O1;-fno-sanitize=all;-g0")
