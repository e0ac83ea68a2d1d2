# Target tests (label `target`): the Cortex-M7 image (targets/cortex_m7) built
# with the cortex-m7 preset's toolchain as part of this build, run on QEMU's
# mps2-an500, and compared with the host; the core's unit tests cross-built
# with the aarch64-linux preset (tests/target/aarch64) and run under
# qemu-aarch64. Never skipped: without a cross toolchain or QEMU neither is
# built and target.toolchain fails naming the Debian packages to install
# (./osftde.sh test installs them).
include(${CMAKE_CURRENT_SOURCE_DIR}/check_toolchain.cmake)

set(m7_dir ${CMAKE_CURRENT_BINARY_DIR}/cortex-m7)
set(m7_elf ${m7_dir}/targets/cortex_m7/osftde_m7.elf)
set(aarch64_dir ${CMAKE_CURRENT_BINARY_DIR}/aarch64-linux)
set(aarch64_tests ${aarch64_dir}/tests/target/aarch64/unit_tests_aarch64)
set(aarch64_probe ${aarch64_dir}/tests/target/aarch64/minitest_probe)
set(m7_built OFF)
if(NOT OSFTDE_TARGET_MISSING)
  set(m7_built ON)
  include(ExternalProject)
  # The cortex-m7 preset (toolchains/arm-none-eabi.cmake, its CPU and flags) into
  # a directory of this build; this build's nominal_inertia_tool makes A_bar.
  # One compile at a time inside: the outer build's jobs are the machine's cores.
  ExternalProject_Add(osftde_cortex_m7
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${m7_dir}
    CONFIGURE_COMMAND ${CMAKE_COMMAND} --preset cortex-m7 -S ${PROJECT_SOURCE_DIR} -B ${m7_dir}
                      -DOSFTDE_NOMINAL_INERTIA_TOOL=$<TARGET_FILE:nominal_inertia_tool>
    BUILD_COMMAND ${CMAKE_COMMAND} --build ${m7_dir} -j 1
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON
    BUILD_BYPRODUCTS ${m7_elf}
    DEPENDS nominal_inertia_tool
    LOG_CONFIGURE ON LOG_OUTPUT_ON_FAILURE ON)
  # The aarch64 unit tests, one compile at a time as above; with clang (the
  # preset's -O1), which compiles them in about 2/3 of GCC's time
  # (toolchains/aarch64-linux-gnu.cmake). Not -O0: it compiles in 1/2 of GCC's
  # time, but the tests then take 91 s of CPU under qemu-aarch64 instead of 4.
  ExternalProject_Add(osftde_aarch64_linux
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${aarch64_dir}
    CONFIGURE_COMMAND ${CMAKE_COMMAND} --preset aarch64-linux -S ${PROJECT_SOURCE_DIR} -B ${aarch64_dir}
                      -DOSFTDE_AARCH64_COMPILER=clang
                      -DOSFTDE_GENERATED_INCLUDE_DIR=${CMAKE_BINARY_DIR}/generated
    BUILD_COMMAND ${CMAKE_COMMAND} --build ${aarch64_dir} -j 1
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON
    BUILD_BYPRODUCTS ${aarch64_tests} ${aarch64_probe}
    DEPENDS osftde_nominal_inertia_headers
    LOG_CONFIGURE ON LOG_OUTPUT_ON_FAILURE ON)
else()
  string(JOIN " " missing ${OSFTDE_TARGET_MISSING})
  message(WARNING "Cortex-M7 image and aarch64 tests not built: missing Debian packages ${missing}; "
                  "the target tests will fail until they are installed and this build reconfigured")
endif()

add_test(NAME target.toolchain
         COMMAND ${CMAKE_COMMAND} -DCHECK=ON -DBUILT=${m7_built} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_toolchain.cmake)
set_tests_properties(target.toolchain PROPERTIES LABELS target FIXTURES_SETUP m7_toolchain)

# Flash and RAM against the budgets (the link already fails beyond them).
add_test(NAME target.m7_memory_budget
         COMMAND ${CMAKE_COMMAND} -DSIZE=arm-none-eabi-size -DELF=${m7_elf} -DFLASH_KIB=256 -DRAM_KIB=128
                 -P ${PROJECT_SOURCE_DIR}/cmake/image_size_report.cmake)
set_tests_properties(target.m7_memory_budget PROPERTIES LABELS target FIXTURES_REQUIRED m7_toolchain)

# The paper's scenario on the image: completes, no fault, no overrun; its log is the next test's input.
set(m7_log ${CMAKE_CURRENT_BINARY_DIR}/osftde_m7_paper.log)
add_test(NAME target.m7_paper_osftde
         COMMAND ${CMAKE_COMMAND} -DQEMU=qemu-system-arm -DELF=${m7_elf} -DOUT=${m7_log}
                 "-DEXPECT_REGEX=osftde_m7: PASS" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu.cmake)
set_tests_properties(target.m7_paper_osftde PROPERTIES LABELS target TIMEOUT 180
  FIXTURES_REQUIRED m7_toolchain FIXTURES_SETUP m7_paper_log)

add_executable(m7_compare m7_compare.cpp)
target_link_libraries(m7_compare PRIVATE osftde::sim osftde::generated)
target_compile_options(m7_compare PRIVATE ${OSFTDE_WARNINGS})
add_test(NAME target.m7_matches_host COMMAND m7_compare ${m7_log})
set_tests_properties(target.m7_matches_host PROPERTIES LABELS target FIXTURES_REQUIRED m7_paper_log)

# The Panda target step (position + orientation + null-space posture) on the
# image in double and float, the benchmark's open-loop replay; then every
# torque against the host's (README "Cortex-M7 image": the tolerances).
set(m7_panda_log ${CMAKE_CURRENT_BINARY_DIR}/osftde_m7_panda.log)
add_test(NAME target.m7_panda_step
         COMMAND ${CMAKE_COMMAND} -DQEMU=qemu-system-arm -DELF=${m7_elf} -DOUT=${m7_panda_log} -DAPPEND=--panda
                 "-DEXPECT_REGEX=osftde_m7 panda: PASS" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu.cmake)
set_tests_properties(target.m7_panda_step PROPERTIES LABELS target TIMEOUT 180
  FIXTURES_REQUIRED m7_toolchain FIXTURES_SETUP m7_panda_log)
add_executable(m7_panda_compare m7_panda_compare.cpp)
target_link_libraries(m7_panda_compare PRIVATE osftde::core osftde::core_float osftde::generated)
target_include_directories(m7_panda_compare PRIVATE ${PROJECT_SOURCE_DIR}/sim/include)
target_compile_options(m7_panda_compare PRIVATE ${OSFTDE_WARNINGS})
add_test(NAME target.m7_panda_matches_host COMMAND m7_panda_compare ${m7_panda_log})
set_tests_properties(target.m7_panda_matches_host PROPERTIES LABELS target FIXTURES_REQUIRED m7_panda_log)

# No heap: a malloc traps (exit 4), an operator new fails the link.
add_test(NAME target.m7_heap_traps
         COMMAND ${CMAKE_COMMAND} -DQEMU=qemu-system-arm -DELF=${m7_elf} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/heap_trap.log
                 -DAPPEND=--heap-trap-check -DEXPECT_STATUS=4 "-DEXPECT_REGEX=HEAP: malloc\\(16\\) called"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu.cmake)
set_tests_properties(target.m7_heap_traps PROPERTIES LABELS target FIXTURES_REQUIRED m7_toolchain)
add_test(NAME target.m7_new_fails_link
         COMMAND ${CMAKE_COMMAND} --build ${m7_dir} --target osftde_m7_new_probe)
set_tests_properties(target.m7_new_fails_link PROPERTIES LABELS target FIXTURES_REQUIRED m7_toolchain
  PASS_REGULAR_EXPRESSION "undefined reference to `operator new")

# The core's unit tests on aarch64 Linux under qemu-aarch64 (tests/target/aarch64):
# the runner exits non-zero when a test fails or none ran.
add_test(NAME target.aarch64_unit_tests COMMAND qemu-aarch64 ${aarch64_tests} -v)
set_tests_properties(target.aarch64_unit_tests PROPERTIES LABELS target TIMEOUT 300 FIXTURES_REQUIRED m7_toolchain)
# The runner's own check: three failing tests of four reported, all run.
add_test(NAME target.aarch64_minitest_catches_failures COMMAND qemu-aarch64 ${aarch64_probe} -v)
set_tests_properties(target.aarch64_minitest_catches_failures PROPERTIES LABELS target FIXTURES_REQUIRED m7_toolchain
  PASS_REGULAR_EXPRESSION "Errors \\(FAILURES\\) \\(4 tests, 4 ran, 3 failures\\)")
