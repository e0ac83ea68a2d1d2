# libFuzzer targets for the CAN decoders and their two stateful consumers
# (label fuzz; see tests/fuzz/README.md). The project builds with GCC;
# libFuzzer is clang's, so these are built by custom commands invoking clang++
# on the sources they need, with ASan + UBSan, at -O1 -g1, as part of ALL.
# Each ctest entry replays the committed seeds (corpus/<target>/) and fuzzes
# for 8 s; new inputs go to the build tree, never into the source tree.
# Needs CMake >= 3.20 (DEPFILE with Ninja; the project asks for 3.22).

option(OSFTDE_BUILD_FUZZERS "Build the libFuzzer targets with clang++ (needs clang, libclang-rt-14-dev)" ON)
if(NOT OSFTDE_BUILD_FUZZERS)
  message(STATUS "libFuzzer targets: not built (OSFTDE_BUILD_FUZZERS=OFF)")
  return()
endif()

# clang 14 first: libclang-rt-14-dev carries its fuzzer runtime.
find_program(OSFTDE_FUZZ_CXX NAMES clang++-14 clang++ DOC "clang++ that builds the libFuzzer targets")
string(CONCAT fuzz_packages_hint
       "The libFuzzer targets (tests/fuzz) need clang++ and its fuzzer and sanitizer runtimes, "
       "Debian 12 packages clang and libclang-rt-14-dev. As root:\n"
       "  apt-get update && apt-get install -y clang libclang-rt-14-dev\n"
       "(or configure with -DOSFTDE_BUILD_FUZZERS=OFF to leave the fuzz tests out).")
if(NOT OSFTDE_FUZZ_CXX)
  message(FATAL_ERROR "No clang++ found (OSFTDE_FUZZ_CXX).\n${fuzz_packages_hint}")
endif()

set(fuzz_sanitize -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(fuzz_common -std=c++17 -O1 -g1 ${fuzz_sanitize})

# The toolchain check: compile and link a fuzzer, every configure (well under
# a second). A missing runtime (libclang_rt.fuzzer) fails here, not at build time.
set(check_dir ${CMAKE_CURRENT_BINARY_DIR}/toolchain_check)
file(MAKE_DIRECTORY ${check_dir})
file(WRITE ${check_dir}/check.cpp
     "#include <cstddef>\n#include <cstdint>\n"
     "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
execute_process(
  COMMAND ${OSFTDE_FUZZ_CXX} ${fuzz_common} -fsanitize=fuzzer check.cpp -o check
  WORKING_DIRECTORY ${check_dir}
  RESULT_VARIABLE fuzz_check_rc OUTPUT_VARIABLE fuzz_check_out ERROR_VARIABLE fuzz_check_out)
if(NOT fuzz_check_rc EQUAL 0)
  message(FATAL_ERROR "${OSFTDE_FUZZ_CXX} cannot build a libFuzzer target "
                      "(-fsanitize=fuzzer,address,undefined):\n${fuzz_check_out}\n${fuzz_packages_hint}")
endif()
message(STATUS "libFuzzer targets: ${OSFTDE_FUZZ_CXX}")

get_filename_component(root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
get_target_property(eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(fuzz_includes)
foreach(dir ${root}/core/include ${root}/hal/include ${root}/hal/linux/include ${root}/sim/include ${eigen_includes}
        ${CMAKE_CURRENT_SOURCE_DIR})
  list(APPEND fuzz_includes -I${dir})
endforeach()

# One object per source, compiled once and shared by the fuzzers that link it.
# The code under test gets the coverage instrumentation too (fuzzer-no-link).
set(obj_dir ${CMAKE_CURRENT_BINARY_DIR}/obj)
file(MAKE_DIRECTORY ${obj_dir})
function(osftde_fuzz_object out_var src)
  get_filename_component(stem ${src} NAME_WE)
  get_filename_component(parent ${src} DIRECTORY)
  get_filename_component(parent ${parent} NAME)
  set(obj ${obj_dir}/${parent}_${stem}.o)
  file(RELATIVE_PATH rel ${root} ${src})
  add_custom_command(
    OUTPUT ${obj}
    COMMAND ${OSFTDE_FUZZ_CXX} ${fuzz_common} -fsanitize=fuzzer-no-link -Wall -Wextra ${fuzz_includes}
            -MD -MF ${obj}.d -c ${src} -o ${obj}
    DEPENDS ${src}
    DEPFILE ${obj}.d
    COMMENT "clang++ (libFuzzer, ASan, UBSan) ${rel}"
    VERBATIM)
  set(${out_var} ${obj} PARENT_SCOPE)
endfunction()

# The sources each fuzzer needs, besides its own file.
set(hal_src ${root}/hal/src/canopen)
set(fuzz_targets canopen_protocol canopen_pdo cia402 socketcan_error_frame canopen_master emulated_drive)
set(sources_canopen_protocol ${hal_src}/protocol.cpp)
set(sources_canopen_pdo ${hal_src}/pdo.cpp ${hal_src}/cia402.cpp)
set(sources_cia402 ${hal_src}/cia402.cpp)
set(sources_socketcan_error_frame ${root}/hal/linux/src/socketcan.cpp)
set(sources_canopen_master ${hal_src}/master.cpp ${hal_src}/sdo_client.cpp ${hal_src}/protocol.cpp ${hal_src}/pdo.cpp ${hal_src}/cia402.cpp
                           ${hal_src}/joint_map.cpp ${hal_src}/bus_load.cpp)
set(sources_emulated_drive ${root}/sim/src/emulated_drive.cpp ${hal_src}/protocol.cpp ${hal_src}/pdo.cpp
                           ${hal_src}/cia402.cpp ${hal_src}/joint_map.cpp)
# Longest input: the decoders see up to 100 frames per input, the stateful
# consumers up to 400 (a bring-up alone is about 150).
set(max_len_canopen_protocol 1100)
set(max_len_canopen_pdo 1100)
set(max_len_cia402 1100)
set(max_len_socketcan_error_frame 1100)
set(max_len_canopen_master 4400)
set(max_len_emulated_drive 4400)

set(object_of)  # dedup: source path -> object
set(fuzz_binaries)
foreach(t ${fuzz_targets})
  set(objs)
  foreach(src ${CMAKE_CURRENT_SOURCE_DIR}/${t}_fuzzer.cpp ${sources_${t}})
    string(MAKE_C_IDENTIFIER ${src} key)
    if(NOT DEFINED obj_${key})
      osftde_fuzz_object(obj ${src})
      set(obj_${key} ${obj})
    endif()
    list(APPEND objs ${obj_${key}})
  endforeach()
  set(bin ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${t})
  add_custom_command(
    OUTPUT ${bin}
    COMMAND ${OSFTDE_FUZZ_CXX} ${fuzz_common} -fsanitize=fuzzer ${objs} -o ${bin}
    DEPENDS ${objs}
    COMMENT "Linking libFuzzer target fuzz_${t}"
    VERBATIM)
  list(APPEND fuzz_binaries ${bin})

  # ctest: the seeds, then 8 s of fuzzing (run_fuzzer.cmake); new inputs into
  # the build tree's corpus/<target>, emptied at the start of each run;
  # crashes into artifacts/<target>.
  add_test(NAME fuzz.${t}
           COMMAND ${CMAKE_COMMAND} -DFUZZER=${bin} -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/corpus/${t} -DARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${t}
                   -DSECONDS=8 -DMAX_LEN=${max_len_${t}} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz.${t} PROPERTIES LABELS fuzz TIMEOUT 60 ENVIRONMENT "UBSAN_OPTIONS=print_stacktrace=1")
endforeach()

# All of them, built by ALL; `--target fuzzers` builds only these.
add_custom_target(fuzzers ALL DEPENDS ${fuzz_binaries})
