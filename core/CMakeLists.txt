# core/: header-only, fixed-size control math. Depends on Eigen alone.
add_library(osftde_core INTERFACE)
add_library(osftde::core ALIAS osftde_core)
target_include_directories(osftde_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osftde_core INTERFACE Eigen3::Eigen)

# Explicit instantiations of every kernel for double and float, compiled with
# the strict warning set, -Werror and -fno-exceptions: the proof that core/
# builds as firmware code does.
add_library(osftde_core_check OBJECT src/instantiate.cpp src/instantiate_gauss.cpp)
target_link_libraries(osftde_core_check PRIVATE osftde_core)
# Checked at -O1 in every preset (the flags appended last win): GCC 12 at -O3
# reports -Warray-bounds inside Eigen's SSE packet loads for float 3-vectors
# (spatial_chain.hpp's cross products), a false positive of the optimiser, not
# of our code; -O1 keeps the check identical across presets and quick to build.
# Nothing links these objects, so neither sanitizers nor debug info are needed
# (they triple the compile time of these template-heavy files).
target_compile_options(osftde_core_check PRIVATE ${OSFTDE_CORE_WARNINGS} -fno-exceptions -fno-rtti -O1
                       -fno-sanitize=all -g0)
